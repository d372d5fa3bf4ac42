// The procedural city (issue 9): deterministic, its buildings where the options put them, warm
// windows and sun-heated roofs in LWIR, a glTF round trip that keeps every triangle and
// material, and the checked-in default scene equal to what the generator writes.
#include "scenes/city_generator.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "scenes/gltf_loader.h"
#include "scenes/gltf_writer.h"

namespace panoptes::scenes {
namespace {

const Mesh& MeshNamed(const Scene& s, const std::string& name) {
  for (const auto& m : s.meshes)
    if (m.name == name) return m;
  ADD_FAILURE() << "no mesh " << name;
  return s.meshes[0];
}

TEST(CityGenerator, BuildingsLieBetweenNearAndFarWithWarmWindowsAndHotRoofs) {
  CityOptions o;
  const Scene s = MakeCity(o);
  // World y up: every facade vertex is at |z| from near_m (the fronts) to far_m plus a depth.
  double nearest = 1e9, farthest = 0, top = 0;
  for (const char* wall : {"wall_plaster", "wall_brick", "wall_concrete"}) {
    for (const auto& p : MeshNamed(s, wall).positions) {
      nearest = std::min(nearest, double(std::abs(p.z())));
      farthest = std::max(farthest, double(std::abs(p.z())));
      top = std::max(top, double(p.y()));
      EXPECT_GE(p.y(), 0.f);
    }
  }
  EXPECT_GE(nearest, o.near_m - 1e-4);
  EXPECT_LT(nearest, 40);        // buildings close to the line (the paper's near zone)
  EXPECT_GT(farthest, 300);      // and far
  EXPECT_LE(farthest, o.far_m + 30 + 1e-4);
  EXPECT_GT(top, 25);
  EXPECT_GT(MeshNamed(s, "window_glass").indices.size() / 3, 2000u);
  const auto& mats = s.materials;
  auto temp = [&](const std::string& name) { return mats[size_t(MeshNamed(s, name).material)].temperature_K; };
  EXPECT_GT(temp("window_glass"), temp("wall_plaster"));
  EXPECT_GT(temp("roof_bitumen"), o.ambient_temperature_K + 10);
  EXPECT_FALSE(MeshNamed(s, "roof_tile").indices.empty());  // gabled roofs: ridges
  // Deterministic per seed, different across seeds.
  const Scene again = MakeCity(o);
  EXPECT_EQ(again.meshes[5].positions, s.meshes[5].positions);
  o.seed = 2;
  EXPECT_NE(MakeCity(o).meshes[5].positions, s.meshes[5].positions);
}

TEST(CityGenerator, GltfRoundTripAndTheCheckedInDefault) {
  const Scene s = MakeCity(CityOptions{});
  const std::string path = (std::filesystem::temp_directory_path() / "panoptes_city_test.glb").string();
  WriteGltf(s, path);
  for (const std::string& file : {path, std::string(PANOPTES_SCENES_DIR) + "/city/default_city.glb"}) {
    const auto back = LoadGltf(file).scene;
    ASSERT_EQ(back.meshes.size(), s.meshes.size()) << file;
    for (size_t m = 0; m < s.meshes.size(); ++m) {
      EXPECT_EQ(back.meshes[m].positions, s.meshes[m].positions) << file << " mesh " << s.meshes[m].name;
      EXPECT_EQ(back.meshes[m].indices, s.meshes[m].indices) << file;
      EXPECT_FLOAT_EQ(back.MaterialOf(back.meshes[m]).temperature_K, s.MaterialOf(s.meshes[m]).temperature_K) << file;
      EXPECT_FLOAT_EQ(back.MaterialOf(back.meshes[m]).lwir_emissivity, s.MaterialOf(s.meshes[m]).lwir_emissivity) << file;
    }
  }
  std::filesystem::remove(path);
}

TEST(CityGenerator, OptionsAreChecked) {
  CityOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.near_m = 2;  // inside the street
  EXPECT_FALSE(o.IsValid(&why));
  o = CityOptions{};
  o.far_m = o.near_m + 5;
  EXPECT_FALSE(o.IsValid(&why));
}

}  // namespace
}  // namespace panoptes::scenes
