# Unit tests (label "unit", seconds) mirror the source tree; end-to-end tests are labelled "e2e".
panoptes_add_test(core_tests
  SOURCES core/brown_conrady_test.cc core/intrinsics_test.cc core/camera_yaml_test.cc
  LINKS panoptes::core Ceres::ceres)
panoptes_add_test(scenes_tests
  SOURCES scenes/gltf_loader_test.cc scenes/target_generator_test.cc
  LINKS panoptes::scenes nlohmann_json::nlohmann_json)
panoptes_add_test(sim_tests
  SOURCES sim/renderer_test.cc
  LINKS panoptes::sim)
