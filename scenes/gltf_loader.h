// glTF 2.0 loader (.gltf with external or embedded buffers, .glb) into a renderer-neutral Scene.
// tinygltf parses the JSON; every accessor, buffer view, index and GLB chunk is bounds-checked
// here before it is read (tinygltf itself does not check all of them).
#pragma once

#include <string>
#include <vector>

#include "scenes/scene.h"

namespace panoptes::scenes {

// What the file held, per primitive, in its own (local) coordinates: for tests and reports.
struct GltfPrimitiveInfo {
  int mesh = 0, primitive = 0;
  int mode = 4;            // glTF primitive mode
  size_t vertex_count = 0;
  size_t index_count = 0;  // 0 when the primitive has no indices
  Eigen::Vector3f local_min, local_max;
};

struct GltfLoadResult {
  Scene scene;
  std::vector<GltfPrimitiveInfo> primitives;  // each primitive of each mesh once
  std::vector<std::string> warnings;          // e.g. skipped point/line primitives
};

// Throws InputError("<path>: <element>: <what was wrong>") on any malformed input.
GltfLoadResult LoadGltf(const std::string& path);

}  // namespace panoptes::scenes
