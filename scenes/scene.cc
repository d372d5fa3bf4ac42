#include "scenes/scene.h"

namespace panoptes::scenes {

Eigen::Vector3f Texture::SampleBilinear(float u, float v) const {
  if (rgb.empty()) return Eigen::Vector3f::Ones();
  const float x = u * width - 0.5f, y = v * height - 0.5f;
  const float fx = std::floor(x), fy = std::floor(y);
  const float ax = x - fx, ay = y - fy;
  auto at = [&](int i, int j) -> const Eigen::Vector3f& {
    i = ((i % width) + width) % width;
    j = ((j % height) + height) % height;
    return rgb[size_t(j) * width + i];
  };
  const int i0 = int(fx), j0 = int(fy);
  return (1 - ay) * ((1 - ax) * at(i0, j0) + ax * at(i0 + 1, j0)) +
         ay * ((1 - ax) * at(i0, j0 + 1) + ax * at(i0 + 1, j0 + 1));
}

size_t Scene::TriangleCount() const {
  size_t n = 0;
  for (const auto& m : meshes) n += m.indices.size() / 3;
  return n;
}

size_t Scene::VertexCount() const {
  size_t n = 0;
  for (const auto& m : meshes) n += m.positions.size();
  return n;
}

Eigen::AlignedBox3f Scene::Bounds() const {
  Eigen::AlignedBox3f b;
  for (const auto& m : meshes)
    for (const auto& p : m.positions) b.extend(p);
  return b;
}

}  // namespace panoptes::scenes
