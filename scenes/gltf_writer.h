// Writes a Scene as a self-contained glTF 2.0 file (.gltf with the buffer embedded as a data URI,
// or .glb), with the per-band material properties in material extras "panoptes".
#pragma once

#include <string>

#include "scenes/scene.h"

namespace panoptes::scenes {

// Throws InputError(path) when the file cannot be written. Textures are not written.
void WriteGltf(const Scene& scene, const std::string& path);

}  // namespace panoptes::scenes
