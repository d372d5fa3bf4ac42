#include "scenes/target_generator.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "scenes/gltf_loader.h"
#include "scenes/gltf_writer.h"

namespace panoptes::scenes {
namespace {

// The default scenario's target file is what the generator writes with default options.
TEST(TargetGenerator, CheckedInDefaultTargetMatchesGenerator) {
  const auto file = LoadGltf(std::string(PANOPTES_SCENES_DIR) + "/targets/heated_chessboard_9x6.gltf");
  const Scene gen = MakeChessboardTarget(TargetOptions{});
  ASSERT_EQ(file.scene.meshes.size(), gen.meshes.size());
  for (size_t m = 0; m < gen.meshes.size(); ++m) {
    ASSERT_EQ(file.scene.meshes[m].positions.size(), gen.meshes[m].positions.size());
    for (size_t i = 0; i < gen.meshes[m].positions.size(); ++i)
      EXPECT_EQ(file.scene.meshes[m].positions[i], gen.meshes[m].positions[i]);
    EXPECT_EQ(file.scene.meshes[m].indices, gen.meshes[m].indices);
  }
  ASSERT_EQ(file.scene.materials.size(), 2u);
  EXPECT_FLOAT_EQ(file.scene.materials[0].lwir_emissivity, 0.95f);
  EXPECT_FLOAT_EQ(file.scene.materials[0].temperature_K, 318.15f);
  EXPECT_FLOAT_EQ(file.scene.materials[1].lwir_emissivity, 0.08f);
}

// The squares' corners are exactly at the inner-corner object points (c s, r s, 0), and the
// two materials alternate like a chessboard.
TEST(TargetGenerator, SquaresSitOnTheObjectPointGrid) {
  TargetOptions o;
  o.cols = 5;
  o.rows = 4;
  o.square_m = 0.1;
  const Scene s = MakeChessboardTarget(o);
  const auto& squares = s.meshes[1];
  // (cols+1)(rows+1) = 30 squares, half of them (rounded up: corner squares) metal.
  EXPECT_EQ(squares.indices.size() / 6, 15u);
  for (const auto& p : squares.positions) {
    EXPECT_NEAR(std::remainder(p.x(), 0.1), 0.0, 1e-6);
    EXPECT_NEAR(std::remainder(p.y(), 0.1), 0.0, 1e-6);
    EXPECT_EQ(p.z(), 0.0f);
  }
  const auto b = s.Bounds();
  EXPECT_NEAR(b.min().x(), -0.1 - o.border_m, 1e-6);
  EXPECT_NEAR(b.max().y(), 0.4 + o.border_m, 1e-6);
}

TEST(TargetGenerator, WarpBulgesTowardTheViewer) {
  TargetOptions o;
  o.warp_m = 0.01;
  o.subdivisions = 4;
  const Eigen::Vector3d c = TargetSurfacePoint(o, 0.6, 0.375);  // plate centre
  EXPECT_NEAR(c.z(), -0.01, 1e-12);
  const Eigen::Vector3d corner = TargetSurfacePoint(o, -0.3, -0.3);
  EXPECT_NEAR(corner.z(), 0.0, 1e-12);
  const auto path = (std::filesystem::temp_directory_path() / "panoptes_warped.glb").string();
  WriteGltf(MakeChessboardTarget(o), path);
  const auto back = LoadGltf(path);
  EXPECT_NEAR(back.scene.Bounds().min().z(), -0.01, 1e-4);
}

TEST(TargetGenerator, OptionsValidation) {
  TargetOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.square_emissivity = 1.5;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("emissivities"), std::string::npos);
}

}  // namespace
}  // namespace panoptes::scenes
