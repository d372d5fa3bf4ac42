#include "validation/city_views.h"

#include <filesystem>

#include "core/common/counter_rng.h"
#include "sim/renderer.h"
#include "sim/sensor_model.h"

namespace panoptes::validation {

std::string DefaultCityGltf() {
  return (std::filesystem::path(DefaultScenesDir()) / "city" / "default_city.glb").string();
}

const Eigen::Matrix3d& ZupFromCity() {
  static const Eigen::Matrix3d C = (Eigen::Matrix3d() << 1, 0, 0, 0, 0, -1, 0, 1, 0).finished();
  return C;
}

const Eigen::Matrix3d& BodyFromLevelRig() {
  static const Eigen::Matrix3d R = (Eigen::Matrix3d() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished();
  return R;
}

sim::RenderOptions CityRenderOptions(const Scenario& s) {
  sim::RenderOptions ro = s.render;
  ro.lighting.sun_direction_world = Eigen::Vector3d(0.35, 0.8, -0.45);  // y up: the sun high, to the left
  ro.cast_shadows = true;
  return ro;
}

cv::Mat RenderCityFrame(const Scenario& s, const SimCamera& c, const sim::EmbreeScene& city, const geometry::Pose& T_city_cam,
                        const std::string& key) {
  sim::RenderOptions ro = CityRenderOptions(s);
  ro.frame = StreamSeed(s.seed, key);
  // Outdoors the cameras expose themselves; the VIS ones in colour.
  sim::SensorModel sensor = c.sensor;
  sensor.auto_exposure = true;
  const cv::Mat radiance = c.sensor.band == sim::Band::kVis ? sim::RenderRadianceRgb(city, c.truth, T_city_cam, ro)
                                                             : sim::RenderRadiance(city, c.truth, T_city_cam, c.sensor.band, ro);
  return sim::ApplySensor(radiance, sensor, sim::NoiseKey{s.seed, ro.frame, c.name, true});
}

}  // namespace panoptes::validation
