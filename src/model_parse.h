// Internal: the model keys, parsed from an already loaded YAML document (the
// scenario loader reuses them).
#ifndef CRADLE_SRC_MODEL_PARSE_H_
#define CRADLE_SRC_MODEL_PARSE_H_

#include <string>

#include "cradle/model.h"
#include "yaml_util.h"

namespace cradle {
namespace internal {

// The model at `root`, and its `estimator:` section into `options`.
bool ParseModel(const YamlReader& reader, const YAML::Node& root, Model* model,
                EstimatorOptions* options, std::string* error);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_MODEL_PARSE_H_
