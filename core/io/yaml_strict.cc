#include "core/io/yaml_strict.h"

#include <cmath>
#include <fstream>

#include "core/common/error.h"
#include "core/io/files.h"

namespace panoptes::io::yaml {

// Numbers of a YAML sequence, exactly `n` of them (a nested 4x4 list counts as 16).
std::vector<double> Numbers(const YAML::Node& node, size_t n, const std::string& where) {
  std::vector<double> v;
  PANOPTES_INPUT_CHECK(node.IsSequence(), where, "expected a list of " << n << " numbers");
  for (const auto& e : node) {
    if (e.IsSequence()) {
      for (const auto& x : e) v.push_back(x.as<double>());
    } else {
      v.push_back(e.as<double>());
    }
  }
  PANOPTES_INPUT_CHECK(v.size() == n, where, "expected " << n << " numbers, got " << v.size());
  for (double x : v) PANOPTES_INPUT_CHECK(std::isfinite(x), where, "holds a non-finite number");
  return v;
}

void CheckKeys(const YAML::Node& map, const std::set<std::string>& allowed, const std::string& where) {
  PANOPTES_INPUT_CHECK(map.IsMap(), where, "expected a mapping");
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    PANOPTES_INPUT_CHECK(allowed.count(key), where, "unknown key '" << key << "'");
  }
}

YAML::Node Load(const std::string& path) {
  std::ifstream f(path);
  PANOPTES_INPUT_CHECK(f.good(), path, "cannot open file");
  try {
    return YAML::Load(f);
  } catch (const YAML::Exception& e) {
    throw InputError(path, std::string("not valid YAML: ") + e.what());
  }
}

YAML::Node LoadText(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source, std::string("not valid YAML: ") + e.what());
  }
}

void EmitMatrix(YAML::Emitter& out, const geometry::Pose& T) {
  out << YAML::Flow << YAML::BeginSeq;
  for (double v : geometry::PoseToRowMajor(T)) out << v;
  out << YAML::EndSeq;
}

void EmitNestedMatrix(YAML::Emitter& out, const geometry::Pose& T) {
  out << YAML::BeginSeq;
  for (int r = 0; r < 4; ++r) {
    out << YAML::Flow << YAML::BeginSeq;
    for (int c = 0; c < 4; ++c) out << T.matrix()(r, c);
    out << YAML::EndSeq;
  }
  out << YAML::EndSeq;
}

void Write(const std::string& path, const YAML::Emitter& out) {
  PANOPTES_INPUT_CHECK(out.good(), path, "cannot emit YAML: " << out.GetLastError());
  WriteFileAtomically(path, std::string(out.c_str()) + "\n");
}

}  // namespace panoptes::io::yaml
