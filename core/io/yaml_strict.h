// Strict YAML helpers shared by the project's own YAML files (rig file, dataset description,
// EuRoC sensor.yaml): every error an InputError naming the file and the key.
#pragma once

#include <set>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/common/error.h"
#include "core/geometry/pose.h"

namespace panoptes::io::yaml {

// The parsed file; InputError(path) when it cannot be opened or is not YAML.
YAML::Node Load(const std::string& path);
// The same from a file's text (a bag carries them); `source` names it in errors.
YAML::Node LoadText(const std::string& text, const std::string& source);
// Writes the emitter's document atomically (temp + rename: a reader never sees a part of it);
// InputError(path) on failure.
void Write(const std::string& path, const YAML::Emitter& out);
// InputError(where) unless `map` is a mapping whose keys all lie in `allowed`.
void CheckKeys(const YAML::Node& map, const std::set<std::string>& allowed, const std::string& where);
// Exactly `n` finite numbers of a list (a nested 4x4 list counts as 16).
std::vector<double> Numbers(const YAML::Node& node, size_t n, const std::string& where);
// `map[key]` as T, InputError(where: key) when it is missing or not a T.
template <typename T>
T Required(const YAML::Node& map, const std::string& key, const std::string& where) {
  if (!map[key]) throw InputError(where, "missing '" + key + "'");
  try {
    return map[key].as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(where + ": " + key, "has the wrong type");
  }
}
// A pose as 16 row-major numbers in one flow list, or as a nested 4x4 list.
void EmitMatrix(YAML::Emitter& out, const geometry::Pose& T);
void EmitNestedMatrix(YAML::Emitter& out, const geometry::Pose& T);

}  // namespace panoptes::io::yaml
