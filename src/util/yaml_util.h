// Internal: typed access to yaml-cpp nodes with errors that name file, line
// and key instead of throwing.
#ifndef CRADLE_SRC_YAML_UTIL_H_
#define CRADLE_SRC_YAML_UTIL_H_

#include <initializer_list>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "yaml-cpp/yaml.h"

namespace cradle {
namespace internal {

class YamlReader {
 public:
  explicit YamlReader(std::string path) : path_(std::move(path)) {}

  // Parses the file (or, with LoadText, `text` under the reader's name);
  // the document must be a mapping, and no mapping in it may give a key
  // twice (yaml-cpp would keep the first silently).
  bool Load(YAML::Node* root, std::string* error) const;
  bool LoadText(const std::string& text, YAML::Node* root, std::string* error) const;

  // "path:line: " for a node (line of the node itself), or "path: ".
  std::string Where(const YAML::Node& node) const;
  // Where of the value at a dotted key under `root` ("sensor.theta_std";
  // a list's entry by its 0-based index, "contacts.1.side"), or "path: "
  // when the file does not give that key.
  std::string WhereKey(const YAML::Node& root, const std::string& dotted_key) const;

  // Fails if `map` holds a key not in `allowed` (catches typos).
  bool CheckKeys(const YAML::Node& map, const std::string& context,
                 std::initializer_list<const char*> allowed,
                 std::string* error) const;

  // Each getter reads map[key]. With `required` a missing key is an error;
  // otherwise the output keeps its default. Wrong types are errors.
  bool GetDouble(const YAML::Node& map, const std::string& key, bool required,
                 double* value, std::string* error) const;
  bool GetVector2(const YAML::Node& map, const std::string& key, bool required,
                  Eigen::Vector2d* value, std::string* error) const;
  // A list of numbers of any length (at least one).
  bool GetList(const YAML::Node& map, const std::string& key, bool required,
               std::vector<double>* value, std::string* error) const;
  bool GetUint64(const YAML::Node& map, const std::string& key, bool required,
                 unsigned long long* value, std::string* error) const;
  bool GetString(const YAML::Node& map, const std::string& key, bool required,
                 std::string* value, std::string* error) const;
  bool GetMap(const YAML::Node& map, const std::string& key, bool required,
              YAML::Node* value, std::string* error) const;

  const std::string& path() const { return path_; }

 private:
  bool ScalarToDouble(const YAML::Node& node, const std::string& key,
                      double* value, std::string* error) const;
  std::string path_;
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_YAML_UTIL_H_
