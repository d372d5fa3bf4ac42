#include "scenes/city_generator.h"

#include <cmath>
#include <sstream>

#include "core/common/counter_rng.h"

namespace panoptes::scenes {
namespace {

using V3 = Eigen::Vector3f;

// Meshes by material: every quad of a material goes into one mesh.
class Builder {
 public:
  explicit Builder(Scene* s) : s_(s) {}
  int AddMaterial(const Material& m) {
    s_->materials.push_back(m);
    Mesh mesh;
    mesh.name = m.name;
    mesh.material = int(s_->materials.size()) - 1;
    s_->meshes.push_back(mesh);
    return mesh.material;
  }
  // A quad a, b, c, d (counter-clockwise seen from its front).
  void Quad(int material, const V3& a, const V3& b, const V3& c, const V3& d) {
    Mesh& m = s_->meshes[size_t(material)];
    const auto base = uint32_t(m.positions.size());
    for (const V3& p : {a, b, c, d}) m.positions.push_back(p);
    for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) m.indices.push_back(base + i);
  }
  void Triangle(int material, const V3& a, const V3& b, const V3& c) {
    Mesh& m = s_->meshes[size_t(material)];
    const auto base = uint32_t(m.positions.size());
    for (const V3& p : {a, b, c}) m.positions.push_back(p);
    for (uint32_t i : {0u, 1u, 2u}) m.indices.push_back(base + i);
  }
  // An axis-aligned box [x0, x1] x [y0, y1] x [z0, z1]: its four sides and (optionally) its top.
  void Box(int material, float x0, float x1, float y0, float y1, float z0, float z1, int top_material) {
    Quad(material, {x0, y0, z0}, {x1, y0, z0}, {x1, y0, z1}, {x0, y0, z1});  // -y face
    Quad(material, {x1, y1, z0}, {x0, y1, z0}, {x0, y1, z1}, {x1, y1, z1});  // +y face
    Quad(material, {x0, y1, z0}, {x0, y0, z0}, {x0, y0, z1}, {x0, y1, z1});  // -x face
    Quad(material, {x1, y0, z0}, {x1, y1, z0}, {x1, y1, z1}, {x1, y0, z1});  // +x face
    if (top_material >= 0) Quad(top_material, {x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1});
  }

 private:
  Scene* s_;
};

Material Make(const std::string& name, V3 albedo, float swir, float emissivity, double temperature_K) {
  Material m;
  m.name = name;
  m.vis_albedo = albedo;
  m.swir_reflectance = swir;
  m.lwir_emissivity = emissivity;
  m.temperature_K = float(temperature_K);
  return m;
}

}  // namespace

bool CityOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(length_m >= 50 && length_m <= 20000)) os << "length " << length_m << " m must be within 50..20000";
  else if (!(near_m >= street_width_m / 2 + 1 && far_m > near_m + 20 && far_m <= 5000))
    os << "building distances [" << near_m << ", " << far_m << "] m must clear the street and span 20 m, up to 5 km";
  else if (buildings < 0 || buildings > 5000) os << "buildings = " << buildings << " must be within 0..5000";
  else if (!(street_width_m >= 4 && street_width_m <= 60)) os << "street width must be within 4..60 m";
  else if (!(ambient_temperature_K > 200 && ambient_temperature_K < 340 && window_temperature_K > 200 && window_temperature_K < 400))
    os << "temperatures must be plausible (200..340 K ambient)";
  else return true;
  if (why) *why = os.str();
  return false;
}

Scene MakeCity(const CityOptions& o) {
  Scene s;
  Builder b(&s);
  const double T = o.ambient_temperature_K;
  const int grass = b.AddMaterial(Make("grass", {0.12f, 0.22f, 0.08f}, 0.45f, 0.97f, T + 2));
  const int asphalt = b.AddMaterial(Make("asphalt", {0.09f, 0.09f, 0.10f}, 0.11f, 0.95f, T + o.ground_heating_K));
  const int marking = b.AddMaterial(Make("road_marking", {0.75f, 0.75f, 0.72f}, 0.70f, 0.92f, T + o.ground_heating_K - 3));
  const int walls[3] = {b.AddMaterial(Make("wall_plaster", {0.62f, 0.56f, 0.48f}, 0.55f, 0.92f, T + 3)),
                        b.AddMaterial(Make("wall_brick", {0.42f, 0.20f, 0.14f}, 0.40f, 0.93f, T + 4)),
                        b.AddMaterial(Make("wall_concrete", {0.48f, 0.48f, 0.47f}, 0.42f, 0.94f, T + 2))};
  const int window = b.AddMaterial(Make("window_glass", {0.04f, 0.05f, 0.07f}, 0.07f, 0.84f, o.window_temperature_K));
  const int roof_flat = b.AddMaterial(Make("roof_bitumen", {0.13f, 0.13f, 0.13f}, 0.14f, 0.93f, T + o.roof_heating_K));
  const int roof_tile = b.AddMaterial(Make("roof_tile", {0.45f, 0.18f, 0.10f}, 0.35f, 0.91f, T + o.roof_heating_K));
  const int pole = b.AddMaterial(Make("pole_metal", {0.35f, 0.36f, 0.38f}, 0.40f, 0.30f, T));
  const int tree = b.AddMaterial(Make("tree_foliage", {0.06f, 0.16f, 0.05f}, 0.50f, 0.98f, T - 1));

  const float L = float(o.length_m), F = float(o.far_m + 100), w = float(o.street_width_m / 2);
  const float x_lo = -200, x_hi = L + 200;
  // Ground: grass beside the street, the street and its centre line, cross streets every 120 m.
  b.Quad(grass, {x_lo, w, 0}, {x_hi, w, 0}, {x_hi, F, 0}, {x_lo, F, 0});
  b.Quad(grass, {x_lo, -F, 0}, {x_hi, -F, 0}, {x_hi, -w, 0}, {x_lo, -w, 0});
  b.Quad(asphalt, {x_lo, -w, 0}, {x_hi, -w, 0}, {x_hi, w, 0}, {x_lo, w, 0});
  for (float x = x_lo; x + 3 < x_hi; x += 9) b.Quad(marking, {x, -0.08f, 0.01f}, {x + 3, -0.08f, 0.01f}, {x + 3, 0.08f, 0.01f}, {x, 0.08f, 0.01f});
  for (float x = 60; x < L; x += 120)
    for (float side : {-1.f, 1.f}) {
      const float y0 = side > 0 ? w : -F, y1 = side > 0 ? F : -w;
      b.Quad(asphalt, {x - 5, y0, 0.005f}, {x + 5, y0, 0.005f}, {x + 5, y1, 0.005f}, {x - 5, y1, 0.005f});
    }
  // Poles along both kerbs every 30 m; trees between them.
  for (float x = 0; x <= L; x += 30)
    for (float side : {-1.f, 1.f}) {
      const float y = side * (w + 1.5f);
      b.Box(pole, x - 0.1f, x + 0.1f, y - 0.1f, y + 0.1f, 0, 8, pole);
      const float tx = x + 15, ty = side * (w + 4);
      b.Box(tree, tx - 0.2f, tx + 0.2f, ty - 0.2f, ty + 0.2f, 0, 2.5f, -1);
      b.Box(tree, tx - 1.8f, tx + 1.8f, ty - 1.8f, ty + 1.8f, 2.5f, 6.5f, tree);
    }
  // Buildings: fronts from near_m to far_m (denser near the line), 3 m floors with a window per
  // 3.5 m bay, flat or gabled roofs.
  const CounterRng rng(o.seed, CounterRng::StreamId("city/buildings"));
  for (int i = 0; i < o.buildings; ++i) {
    const double u = rng.Uniform(uint64_t(i), 0);
    const float side = rng.Uniform(uint64_t(i), 1) < 0.5 ? -1.f : 1.f;
    const float front = float(o.near_m + (o.far_m - o.near_m) * u * u);
    const float width = float(12 + 26 * rng.Uniform(uint64_t(i), 2)), depth = float(10 + 20 * rng.Uniform(uint64_t(i), 3));
    const int floors = 2 + int(std::floor((front < 80 ? 5 : 16) * rng.Uniform(uint64_t(i), 4)));
    const float height = 3.f * float(floors) + 0.6f;
    const float x0 = float(o.length_m * rng.Uniform(uint64_t(i), 5)), x1 = x0 + width;
    const float y0 = side > 0 ? front : -front - depth, y1 = y0 + depth;
    const int wall = walls[size_t(rng.Bits(uint64_t(i), 6) % 3)];
    const bool gabled = floors <= 5 && rng.Uniform(uint64_t(i), 7) < 0.5;
    b.Box(wall, x0, x1, y0, y1, 0, height, gabled ? -1 : roof_flat);
    if (gabled) {  // ridge along x at the building's middle, 3 m high
      const float ym = 0.5f * (y0 + y1), zr = height + 3;
      b.Quad(roof_tile, {x0, y0, height}, {x1, y0, height}, {x1, ym, zr}, {x0, ym, zr});
      b.Quad(roof_tile, {x1, y1, height}, {x0, y1, height}, {x0, ym, zr}, {x1, ym, zr});
      b.Triangle(wall, {x0, y1, height}, {x0, y0, height}, {x0, ym, zr});
      b.Triangle(wall, {x1, y0, height}, {x1, y1, height}, {x1, ym, zr});
    }
    // Windows 1.4 x 1.6 m, 3 cm proud of every facade, one per bay and floor above the ground floor.
    constexpr float kProud = 0.03f;
    auto facade = [&](const V3& origin, const V3& along, const V3& out, float length) {
      const int bays = int(length / 3.5f);
      if (bays < 1) return;
      const float pitch = length / float(bays);
      for (int f = 1; f < floors; ++f)
        for (int k = 0; k < bays; ++k) {
          const V3 c = origin + along * (pitch * (float(k) + 0.5f)) + out * kProud + V3(0, 0, 3.f * float(f) + 1.6f);
          const V3 h = along * 0.7f, v(0, 0, 0.8f);
          b.Quad(window, c - h - v, c + h - v, c + h + v, c - h + v);
        }
    };
    facade({x0, y0, 0}, {1, 0, 0}, {0, -1, 0}, width);
    facade({x1, y1, 0}, {-1, 0, 0}, {0, 1, 0}, width);
    facade({x0, y1, 0}, {0, -1, 0}, {-1, 0, 0}, depth);
    facade({x1, y0, 0}, {0, 1, 0}, {1, 0, 0}, depth);
  }
  // Built z-up; glTF's frame is y-up: (x, y, z) -> (x, z, -y), a rotation (windings kept).
  for (auto& m : s.meshes)
    for (auto& p : m.positions) p = V3(p.x(), p.z(), -p.y());
  return s;
}

}  // namespace panoptes::scenes
