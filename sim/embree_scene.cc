#include "sim/embree_scene.h"

#include <limits>

#include "core/common/error.h"

namespace panoptes::sim {
namespace {

void OnEmbreeError(void* user, RTCError code, const char* str) {
  auto* last = static_cast<std::string*>(user);
  *last = "Embree error " + std::to_string(int(code)) + ": " + (str ? str : "");
}

}  // namespace

EmbreeScene::EmbreeScene(scenes::Scene scene) : scene_(std::move(scene)), last_error_(new std::string) {
  device_ = rtcNewDevice(nullptr);
  PANOPTES_INPUT_CHECK(device_ != nullptr, "embree", "cannot create device (error "
                                                         << int(rtcGetDeviceError(nullptr)) << ")");
  rtcSetDeviceErrorFunction(device_, OnEmbreeError, last_error_.get());
  rtc_scene_ = rtcNewScene(device_);
  rtcSetSceneBuildQuality(rtc_scene_, RTC_BUILD_QUALITY_HIGH);
  for (size_t mi = 0; mi < scene_.meshes.size(); ++mi) {
    const auto& m = scene_.meshes[mi];
    RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), m.positions.size()));
    auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(unsigned), m.indices.size() / 3));
    PANOPTES_INPUT_CHECK(v && t, "embree", "cannot allocate mesh '" << m.name << "': " << *last_error_);
    for (size_t i = 0; i < m.positions.size(); ++i)
      for (int k = 0; k < 3; ++k) v[3 * i + k] = m.positions[i][k];
    std::copy(m.indices.begin(), m.indices.end(), t);
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(rtc_scene_, g);
    PANOPTES_CHECK(id == mi);  // geometry ids are the mesh indices
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(rtc_scene_);
  PANOPTES_INPUT_CHECK(last_error_->empty(), "embree", "scene build failed: " << *last_error_);
}

EmbreeScene::~EmbreeScene() {
  if (rtc_scene_) rtcReleaseScene(rtc_scene_);
  if (device_) rtcReleaseDevice(device_);
}

bool EmbreeScene::Intersect(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear,
                            float tfar, SurfaceHit* hit) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = org.x(); rh.ray.org_y = org.y(); rh.ray.org_z = org.z();
  rh.ray.dir_x = dir.x(); rh.ray.dir_y = dir.y(); rh.ray.dir_z = dir.z();
  rh.ray.tnear = tnear;
  rh.ray.tfar = tfar;
  rh.ray.time = 0;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(rtc_scene_, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  hit->t = rh.ray.tfar;
  hit->mesh = int(rh.hit.geomID);
  hit->triangle = rh.hit.primID;
  hit->u = rh.hit.u;
  hit->v = rh.hit.v;
  Eigen::Vector3f n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  n.normalize();
  if (n.dot(dir) > 0) n = -n;  // two-sided surfaces
  hit->normal = n;
  return true;
}

bool EmbreeScene::Occluded(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear,
                           float tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r;
  r.org_x = org.x(); r.org_y = org.y(); r.org_z = org.z();
  r.dir_x = dir.x(); r.dir_y = dir.y(); r.dir_z = dir.z();
  r.tnear = tnear;
  r.tfar = tfar;
  r.time = 0;
  r.mask = 0xFFFFFFFFu;
  r.id = 0;
  r.flags = 0;
  rtcOccluded1(rtc_scene_, &ctx, &r);
  return r.tfar < 0;  // Embree sets tfar = -inf on a hit
}

}  // namespace panoptes::sim
