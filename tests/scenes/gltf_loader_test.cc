#include "scenes/gltf_loader.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/common/error.h"

namespace panoptes::scenes {
namespace {
namespace fs = std::filesystem;

const fs::path kSamples = fs::path(PANOPTES_TEST_DATA_DIR) / "gltf-samples";

// Every stored Khronos sample loads with the counts and accessor bounds that
// expected_summary_derived.json lists (themselves re-checked against the buffers).
TEST(GltfLoader, KhronosSamplesMatchPublishedCountsAndBounds) {
  std::ifstream in(kSamples / "expected_summary_derived.json");
  const auto expected = nlohmann::json::parse(in);
  int files = 0;
  for (const auto& e : expected) {
    const fs::path path = kSamples / e["file"].get<std::string>();
    if (!fs::exists(path)) continue;  // models not stored in the project
    SCOPED_TRACE(path.string());
    const auto r = LoadGltf(path.string());
    ++files;
    const auto& prims = e["primitives"];
    ASSERT_EQ(r.primitives.size(), prims.size());
    for (size_t i = 0; i < prims.size(); ++i) {
      const auto& p = prims[i];
      const auto& got = r.primitives[i];
      EXPECT_EQ(got.vertex_count, p["n_vertices"].get<size_t>());
      EXPECT_EQ(got.index_count, p["n_indices"].is_null() ? 0 : p["n_indices"].get<size_t>());
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(got.local_min[k], p["pos_min"][k].get<double>(), 1e-5 * (1 + std::abs(p["pos_min"][k].get<double>())));
        EXPECT_NEAR(got.local_max[k], p["pos_max"][k].get<double>(), 1e-5 * (1 + std::abs(p["pos_max"][k].get<double>())));
      }
    }
    EXPECT_EQ(r.scene.materials.size(), e["n_materials"].get<size_t>());
  }
  EXPECT_EQ(files, 29);  // every stored .gltf / .glb variant
}

TEST(GltfLoader, BoxHierarchyTexturesAndMaterials) {
  // Box: root node rotates -90 deg about X (Y-up from Z-up); a unit cube keeps its bounds.
  const auto box = LoadGltf((kSamples / "Box/glTF/Box.gltf").string());
  ASSERT_EQ(box.scene.meshes.size(), 1u);
  EXPECT_EQ(box.scene.TriangleCount(), 12u);
  EXPECT_EQ(box.scene.node_count, 2);
  const auto b = box.scene.Bounds();
  EXPECT_NEAR(b.min().x(), -0.5, 1e-6);
  EXPECT_NEAR(b.max().z(), 0.5, 1e-6);
  EXPECT_NEAR(box.scene.materials[0].vis_albedo.x(), 0.8, 1e-6);  // "Red" baseColorFactor
  EXPECT_NEAR(box.scene.materials[0].vis_albedo.y(), 0.0, 1e-6);
  // The same model as .glb, embedded and interleaved gives the same world geometry.
  for (const char* variant : {"Box/glTF-Binary/Box.glb", "Box/glTF-Embedded/Box.gltf", "BoxInterleaved/glTF/BoxInterleaved.gltf"}) {
    const auto other = LoadGltf((kSamples / variant).string());
    ASSERT_EQ(other.scene.meshes.size(), 1u) << variant;
    EXPECT_TRUE(other.scene.Bounds().isApprox(b, 1e-6)) << variant;
  }
  const auto tex = LoadGltf((kSamples / "BoxTextured/glTF/BoxTextured.gltf").string());
  ASSERT_EQ(tex.scene.textures.size(), 1u);
  EXPECT_GT(tex.scene.textures[0].width, 0);
  EXPECT_EQ(tex.scene.materials[0].vis_texture, 0);
  EXPECT_EQ(tex.scene.meshes[0].texcoords.size(), 24u);
  // Sparse accessor: 14 vertices of which some are displaced by the sparse substitution.
  const auto sparse = LoadGltf((kSamples / "SimpleSparseAccessor/glTF/SimpleSparseAccessor.gltf").string());
  EXPECT_NEAR(sparse.primitives[0].local_max.y(), 4.0, 1e-6);
}

// Malformed inputs: each is rejected with an error naming the file and the broken element.
class BadGltf : public ::testing::Test {
 protected:
  static constexpr int kPosition = 2;  // Box.gltf: accessor 2 is POSITION
  fs::path dir = fs::temp_directory_path() / "panoptes_bad_gltf";
  void SetUp() override {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  nlohmann::json BoxJson() {
    std::ifstream in(kSamples / "Box/glTF/Box.gltf");
    return nlohmann::json::parse(in);
  }
  std::string Write(const std::string& name, const nlohmann::json& j, bool with_bin = true) {
    if (with_bin) fs::copy_file(kSamples / "Box/glTF/Box0.bin", dir / "Box0.bin", fs::copy_options::overwrite_existing);
    std::ofstream(dir / name) << j.dump();
    return (dir / name).string();
  }
  void ExpectError(const std::string& path, const std::string& needle) {
    try {
      LoadGltf(path);
      FAIL() << "accepted " << path;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  }
};

TEST_F(BadGltf, TruncatedGlb) {
  std::ifstream in(kSamples / "Box/glTF-Binary/Box.glb", std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  for (size_t keep : {size_t(10), size_t(100), bytes.size() - 40}) {
    const auto p = (dir / ("trunc" + std::to_string(keep) + ".glb")).string();
    std::ofstream(p, std::ios::binary).write(bytes.data(), std::streamsize(keep));
    ExpectError(p, "GLB truncated");
  }
}

TEST_F(BadGltf, AccessorOutOfBounds) {
  auto j = BoxJson();
  j["accessors"][kPosition]["count"] = 100000;  // POSITION past its buffer view
  ExpectError(Write("acc.gltf", j), "accessors[2]");
  j = BoxJson();
  j["accessors"][kPosition]["bufferView"] = 42;
  ExpectError(Write("acc_view.gltf", j), "bufferView 42 out of range");
}

TEST_F(BadGltf, BufferViewOutOfBounds) {
  auto j = BoxJson();
  j["bufferViews"][0]["byteOffset"] = 600;  // 600 + 72 > 648 bytes
  ExpectError(Write("view.gltf", j), "bufferViews[0]");
}

TEST_F(BadGltf, MissingBufferFile) {
  auto j = BoxJson();
  j["buffers"][0]["uri"] = "does_not_exist.bin";
  ExpectError(Write("missing.gltf", j, false), "does_not_exist.bin");
}

TEST_F(BadGltf, NanPositions) {
  fs::copy_file(kSamples / "Box/glTF/Box0.bin", dir / "Box0.bin", fs::copy_options::overwrite_existing);
  // Overwrite the first POSITION float with a NaN.
  auto j = BoxJson();
  const int view = j["accessors"][kPosition]["bufferView"].get<int>();
  const size_t offset = j["bufferViews"][view].value("byteOffset", size_t(0)) + j["accessors"][kPosition].value("byteOffset", size_t(0));
  std::fstream bin(dir / "Box0.bin", std::ios::in | std::ios::out | std::ios::binary);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  bin.seekp(std::streamoff(offset));
  bin.write(reinterpret_cast<const char*>(&nan), 4);
  bin.close();
  std::ofstream(dir / "nan.gltf") << j.dump();
  ExpectError((dir / "nan.gltf").string(), "not finite");
}

TEST_F(BadGltf, IndexPastVertexCount) {
  auto j = BoxJson();
  j["accessors"][kPosition]["count"] = 20;  // indices reach vertex 23, only 20 declared
  ExpectError(Write("index.gltf", j), ">= vertex count 20");
}

TEST_F(BadGltf, NotGltfAtAll) {
  std::ofstream(dir / "junk.gltf") << "{ this is not json";
  ExpectError((dir / "junk.gltf").string(), "glTF parse failed");
  std::ofstream(dir / "junk.glb") << "glTF\x02";
  ExpectError((dir / "junk.glb").string(), "GLB truncated");
  ExpectError((dir / "absent.gltf").string(), "cannot open");
}

TEST_F(BadGltf, MaterialExtrasAreStrict) {
  auto j = BoxJson();
  j["materials"][0]["extras"] = {{"panoptes", {{"lwir_emissivity", 1.7}}}};
  ExpectError(Write("emis.gltf", j), "lwir_emissivity = 1.7");
  j["materials"][0]["extras"] = {{"panoptes", {{"emisivity", 0.5}}}};
  ExpectError(Write("typo.gltf", j), "unknown key 'emisivity'");
}

}  // namespace
}  // namespace panoptes::scenes
