// Internal: the model keys, parsed from an already loaded YAML document (the
// scenario loader reuses them).
#ifndef CRADLE_SRC_MODEL_PARSE_H_
#define CRADLE_SRC_MODEL_PARSE_H_

#include <string>

#include "cradle/model.h"
#include "yaml_util.h"

namespace cradle {
namespace internal {

bool ParseModel(const YamlReader& reader, const YAML::Node& root, Model* model,
                std::string* error);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_MODEL_PARSE_H_
