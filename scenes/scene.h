// Renderer-neutral scene: triangle meshes in the world frame with per-band materials.
// Produced by the glTF loader and the procedural generators; consumed by sim/ (Embree).
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace panoptes::scenes {

// Per-band surface properties (docs/formats.md, glTF material extras "panoptes").
struct Material {
  std::string name;
  Eigen::Vector3f vis_albedo{0.8f, 0.8f, 0.8f};  // linear RGB Lambertian albedo, 0..1
  int vis_texture = -1;                           // index into Scene::textures, multiplies albedo
  float swir_reflectance = 0.5f;                  // Lambertian reflectance over the SWIR band
  float lwir_emissivity = 0.9f;                   // 8–14 µm emissivity, 0..1 (reflectance 1-e)
  // Surface temperature, kelvin; NaN means "at the ambient temperature of the render".
  float temperature_K = std::numeric_limits<float>::quiet_NaN();
};

// Linear-RGB texture, row-major from the top-left texel, sampled with wrap-around.
struct Texture {
  int width = 0, height = 0;
  std::vector<Eigen::Vector3f> rgb;
  Eigen::Vector3f SampleBilinear(float u, float v) const;
};

struct Mesh {
  std::string name;
  std::vector<Eigen::Vector3f> positions;  // world frame, metres
  std::vector<Eigen::Vector2f> texcoords;  // empty or one per vertex
  std::vector<uint32_t> indices;           // triangles, 3 per face, < positions.size()
  int material = -1;                       // index into Scene::materials, -1 = default material
};

// A camera declared in the scene file (glTF cameras), for reference.
struct SceneCamera {
  std::string name;
  bool perspective = true;
  double yfov_rad = 0;  // perspective only
  Eigen::Isometry3d T_world_node = Eigen::Isometry3d::Identity();
};

struct Scene {
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<SceneCamera> cameras;
  int node_count = 0;  // nodes visited while flattening the hierarchy

  const Material& MaterialOf(const Mesh& m) const {
    static const Material kDefault;
    return m.material >= 0 ? materials[m.material] : kDefault;
  }
  size_t TriangleCount() const;
  size_t VertexCount() const;
  Eigen::AlignedBox3f Bounds() const;
};

}  // namespace panoptes::scenes
