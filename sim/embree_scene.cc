#include "sim/embree_scene.h"

#include <limits>

#include "core/common/error.h"

namespace panoptes::sim {
namespace {

SurfaceHit MakeHit(float t, unsigned geom, unsigned prim, float u, float v, Eigen::Vector3f n,
                   const Eigen::Vector3f& dir) {
  SurfaceHit h;
  h.t = t;
  h.mesh = int(geom);
  h.triangle = prim;
  h.u = u;
  h.v = v;
  n.normalize();
  h.normal = n.dot(dir) > 0 ? Eigen::Vector3f(-n) : n;  // two-sided surfaces
  return h;
}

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
    PANOPTES_CHECK_EQ(id, mi);  // geometry ids are the mesh indices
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
  *hit = MakeHit(rh.ray.tfar, rh.hit.geomID, rh.hit.primID, rh.hit.u, rh.hit.v,
                 Eigen::Vector3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z), dir);
  return true;
}

void EmbreeScene::IntersectPacket(const Eigen::Vector3f& org, const Eigen::Vector3f* dirs, int count,
                                  SurfaceHit* hits) const {
  PANOPTES_CHECK_GE(count, 0);
  PANOPTES_CHECK_LE(count, kPacket);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[kPacket];
  for (int k = 0; k < kPacket; ++k) {
    valid[k] = k < count ? -1 : 0;
    const Eigen::Vector3f& d = dirs[k < count ? k : 0];
    rh.ray.org_x[k] = org.x(); rh.ray.org_y[k] = org.y(); rh.ray.org_z[k] = org.z();
    rh.ray.dir_x[k] = d.x(); rh.ray.dir_y[k] = d.y(); rh.ray.dir_z[k] = d.z();
    rh.ray.tnear[k] = 0;
    rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
    rh.ray.time[k] = 0;
    rh.ray.mask[k] = 0xFFFFFFFFu;
    rh.ray.id[k] = unsigned(k);
    rh.ray.flags[k] = 0;
    rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect16(valid, rtc_scene_, &ctx, &rh);
  for (int k = 0; k < count; ++k) {
    SurfaceHit& h = hits[k];
    if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
      h.mesh = -1;
      continue;
    }
    h = MakeHit(rh.ray.tfar[k], rh.hit.geomID[k], rh.hit.primID[k], rh.hit.u[k], rh.hit.v[k],
                Eigen::Vector3f(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]), dirs[k]);
  }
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
