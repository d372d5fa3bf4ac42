# validation: scenarios, stages scored against truth, VTK plots, the panoptes CLI, benchmarks.
panoptes_add_library(validation
  SOURCES scenario.cc intrinsics_stage.cc intrinsics_plots.cc plots.cc imu_stage.cc
  PUBLIC_LINKS panoptes::core panoptes::scenes panoptes::sim nlohmann_json::nlohmann_json
  PRIVATE_LINKS ${VTK_LIBRARIES} X11)
target_compile_definitions(panoptes_validation PRIVATE PANOPTES_SOURCE_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
vtk_module_autoinit(TARGETS panoptes_validation MODULES ${VTK_LIBRARIES})

add_executable(panoptes
  cli/main.cc cli/progress.cc cli/cmd_demo.cc cli/cmd_render.cc cli/cmd_calibrate.cc cli/cmd_generate.cc cli/cmd_allan.cc cli/cmd_simulate.cc)
target_link_libraries(panoptes PRIVATE panoptes::validation CLI11::CLI11)

if(PANOPTES_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
