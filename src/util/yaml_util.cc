#include "util/yaml_util.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "util/csv.h"

namespace cradle {
namespace internal {
namespace {

// A key missing from its mapping (`where`): an error when it is required
// ("missing required key 'k'", or section), else fine (its default
// stands). Returns whether the lookup succeeds.
bool Absent(const std::string& where, const char* what, const std::string& key, bool required,
            std::string* error) {
  if (required) *error = where + "missing required " + what + " '" + key + "'";
  return !required;
}

// A key given twice in one mapping, anywhere under `node`: yaml-cpp keeps
// both entries (lookups find the first), so a repeated key would pass
// silently. Returns the repeat and sets *first to the key first given.
bool FindRepeatedKey(const YAML::Node& node, YAML::Node* first, YAML::Node* repeat) {
  if (node.IsSequence()) {
    for (const YAML::Node& item : node) {
      if (FindRepeatedKey(item, first, repeat)) return true;
    }
    return false;
  }
  if (!node.IsMap()) return false;
  std::vector<YAML::Node> keys;
  for (const auto& entry : node) {
    for (const YAML::Node& earlier : keys) {
      if (entry.first.IsScalar() && earlier.IsScalar() &&
          earlier.Scalar() == entry.first.Scalar()) {
        first->reset(earlier);
        repeat->reset(entry.first);
        return true;
      }
    }
    keys.push_back(entry.first);
    if (FindRepeatedKey(entry.second, first, repeat)) return true;
  }
  return false;
}

}  // namespace

bool YamlReader::Load(YAML::Node* root, std::string* error) const {
  std::ifstream in(path_, std::ios::binary);
  if (!in) {
    *error = path_ + ": cannot open file for reading";
    return false;
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  return LoadText(buffer.str(), root, error);
}

bool YamlReader::LoadText(const std::string& text, YAML::Node* root, std::string* error) const {
  if (text.find('\0') != std::string::npos) {
    *error = path_ + ": binary data (NUL byte); not a YAML text file";
    return false;
  }
  try {
    *root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    *error = path_ + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg;
    return false;
  }
  if (root->IsNull()) {
    *error = path_ + ": empty file";
    return false;
  }
  if (!root->IsMap()) {
    *error = Where(*root) + "expected a mapping of keys (key: value) at the top level";
    return false;
  }
  YAML::Node first, repeat;
  if (FindRepeatedKey(*root, &first, &repeat)) {
    *error = Where(repeat) + "key '" + repeat.Scalar() + "' repeats the one on line " +
             std::to_string(first.Mark().line + 1);
    return false;
  }
  return true;
}

std::string YamlReader::WhereKey(const YAML::Node& root, const std::string& dotted_key) const {
  YAML::Node node = root;
  std::string::size_type begin = 0;
  while (node && (node.IsMap() || node.IsSequence()) && begin <= dotted_key.size()) {
    std::string::size_type end = dotted_key.find('.', begin);
    if (end == std::string::npos) end = dotted_key.size();
    const std::string part = dotted_key.substr(begin, end - begin);
    // (Lookups through a const node: they never add the key.)
    const YAML::Node& parent = node;
    if (parent.IsSequence()) {
      // A list entry by its 0-based index ("contacts.1.side").
      const bool index = !part.empty() && part.find_first_not_of("0123456789") == std::string::npos &&
                         std::stoul(part) < parent.size();
      node.reset(index ? parent[std::stoul(part)] : YAML::Node(YAML::NodeType::Undefined));
    } else {
      node.reset(parent[part]);
    }
    begin = end + 1;
  }
  return node && begin > dotted_key.size() ? Where(node) : path_ + ": ";
}

std::string YamlReader::Where(const YAML::Node& node) const {
  const YAML::Mark mark = node.Mark();
  if (mark.is_null()) return path_ + ": ";
  return path_ + ":" + std::to_string(mark.line + 1) + ": ";
}

bool YamlReader::CheckKeys(const YAML::Node& map, const std::string& context,
                           std::initializer_list<const char*> allowed,
                           std::string* error) const {
  for (const auto& entry : map) {
    const std::string key = entry.first.Scalar();
    const bool known = std::any_of(allowed.begin(), allowed.end(),
                                   [&](const char* a) { return key == a; });
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      *error = Where(entry.first) + "unknown key '" + key + "' in " + context +
               " (known keys: " + list + ")";
      return false;
    }
  }
  return true;
}

bool YamlReader::ScalarToDouble(const YAML::Node& node, const std::string& key,
                                double* value, std::string* error) const {
  if (!node.IsScalar()) {
    *error = Where(node) + "'" + key + "' must be a number";
    return false;
  }
  bool missing = false;
  std::string problem;
  if (!ParseCell(node.Scalar(), value, &missing, &problem) || missing) {
    *error = Where(node) + "'" + key + "': " +
             (missing ? "'" + node.Scalar() + "' is not a number" : problem);
    return false;
  }
  return true;
}

bool YamlReader::GetDouble(const YAML::Node& map, const std::string& key,
                           bool required, double* value,
                           std::string* error) const {
  const YAML::Node node = map[key];
  if (!node) return Absent(Where(map), "key", key, required, error);
  return ScalarToDouble(node, key, value, error);
}

bool YamlReader::GetVector2(const YAML::Node& map, const std::string& key,
                            bool required, Eigen::Vector2d* value,
                            std::string* error) const {
  const YAML::Node node = map[key];
  if (!node) return Absent(Where(map), "key", key, required, error);
  if (!node.IsSequence() || node.size() != 2) {
    *error = Where(node) + "'" + key + "' must be a list of two numbers, e.g. [0.1, 0.2]";
    return false;
  }
  for (std::size_t i = 0; i < 2; ++i) {
    if (!ScalarToDouble(node[i], key, &(*value)(static_cast<Eigen::Index>(i)), error)) {
      return false;
    }
  }
  return true;
}

bool YamlReader::GetList(const YAML::Node& map, const std::string& key, bool required,
                         std::vector<double>* value, std::string* error) const {
  const YAML::Node node = map[key];
  if (!node) return Absent(Where(map), "key", key, required, error);
  if (!node.IsSequence() || node.size() == 0) {
    *error = Where(node) + "'" + key + "' must be a list of numbers, e.g. [0.4, 0.5, 0.6]";
    return false;
  }
  std::vector<double> values(node.size());
  for (std::size_t i = 0; i < node.size(); ++i) {
    if (!ScalarToDouble(node[i], key, &values[i], error)) return false;
  }
  *value = std::move(values);
  return true;
}

bool YamlReader::GetUint64(const YAML::Node& map, const std::string& key,
                           bool required, unsigned long long* value,
                           std::string* error) const {
  const YAML::Node node = map[key];
  if (!node) return Absent(Where(map), "key", key, required, error);
  const std::string text = node.IsScalar() ? node.Scalar() : "";
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos ||
      text.size() > 19) {
    *error = Where(node) + "'" + key + "' must be a non-negative integer";
    return false;
  }
  *value = std::stoull(text);
  return true;
}

bool YamlReader::GetString(const YAML::Node& map, const std::string& key,
                           bool required, std::string* value,
                           std::string* error) const {
  const YAML::Node node = map[key];
  if (!node) return Absent(Where(map), "key", key, required, error);
  if (!node.IsScalar()) {
    *error = Where(node) + "'" + key + "' must be a single word";
    return false;
  }
  *value = node.Scalar();
  return true;
}

bool YamlReader::GetMap(const YAML::Node& map, const std::string& key,
                        bool required, YAML::Node* value,
                        std::string* error) const {
  const YAML::Node node = map[key];
  if (!node) {
    *value = YAML::Node(YAML::NodeType::Undefined);
    return Absent(Where(map), "section", key, required, error);
  }
  if (!node.IsMap()) {
    *error = Where(node) + "'" + key + "' must be a mapping (key: value entries)";
    return false;
  }
  *value = node;
  return true;
}

}  // namespace internal
}  // namespace cradle
