# scenes: glTF assets, the loader into a renderer-neutral Scene, procedural generators.
panoptes_add_library(scenes
  SOURCES scene.cc gltf_loader.cc gltf_writer.cc target_generator.cc city_generator.cc
  PUBLIC_LINKS panoptes::core Eigen3::Eigen
  PRIVATE_LINKS TinyGLTF::TinyGLTF)
target_include_directories(panoptes_scenes PRIVATE /usr/include/stb)
