#include "core/rig/rig.h"

#include <cmath>

#include "core/common/error.h"
#include "core/rig/band.h"
#include "core/rig/measurements.h"

namespace panoptes::rig {

const char* BandName(Band b) {
  switch (b) {
    case Band::kVis: return "vis";
    case Band::kSwir: return "swir";
    case Band::kLwir: return "lwir";
  }
  return "?";
}

Band BandFromName(const std::string& name, const std::string& source) {
  for (Band b : {Band::kVis, Band::kSwir, Band::kLwir})
    if (name == BandName(b)) return b;
  throw InputError(source, "band '" + name + "' is not one of vis, swir, lwir");
}

int64_t SecondsToNs(double t_s) {
  PANOPTES_CHECK(std::isfinite(t_s) && std::abs(t_s) < 9.2e9);
  return int64_t(std::llround(t_s * 1e9));
}

const Sensor* Rig::Find(const std::string& name) const {
  for (const auto& s : sensors)
    if (s.name == name) return &s;
  return nullptr;
}

const Sensor& Rig::Get(const std::string& name, const std::string& source) const {
  const Sensor* s = Find(name);
  PANOPTES_INPUT_CHECK(s != nullptr, source, "the rig has no sensor '" << name << "'");
  return *s;
}

std::vector<const Sensor*> Rig::Cameras() const {
  std::vector<const Sensor*> out;
  for (const auto& s : sensors)
    if (s.kind == SensorKind::kCamera) out.push_back(&s);
  return out;
}

}  // namespace panoptes::rig
