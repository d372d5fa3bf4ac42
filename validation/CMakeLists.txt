# validation: scenarios, stages scored against truth, VTK plots, the panoptes CLI, benchmarks.
# The rig-side commands (calibrate, allan, rig) need only core; the simulator's (demo, render,
# generate, simulate) the validation library.
set(PANOPTES_CLI_SOURCES cli/main.cc cli/progress.cc cli/cmd_calibrate.cc cli/cmd_allan.cc cli/cmd_rig.cc cli/cmd_pano.cc cli/roi_options.cc cli/cmd_dataset.cc cli/cmd_lidar.cc cli/cmd_record.cc cli/recording_target.cc cli/cmd_emulate.cc cli/cmd_live.cc)
if(PANOPTES_WITH_SIM)
  panoptes_add_library(validation
    SOURCES scenario.cc intrinsics_stage.cc intrinsics_plots.cc plots.cc imu_stage.cc rig_dataset.cc rig_stage.cc pano_stage.cc pano_scoring.cc city_views.cc flight_dataset.cc
            campaign.cc campaign_report.cc campaign_run.cc mpi_session.cc demo.cc report.cc
    PUBLIC_LINKS panoptes::core panoptes::scenes panoptes::sim nlohmann_json::nlohmann_json MPI::MPI_CXX
    PRIVATE_LINKS ${VTK_LIBRARIES} X11 TBB::tbb)
  target_compile_definitions(panoptes_validation PRIVATE PANOPTES_SOURCE_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
  # The software version the reports name.
  execute_process(COMMAND git describe --always --dirty WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE PANOPTES_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT PANOPTES_GIT_DESCRIBE)
    set(PANOPTES_GIT_DESCRIBE "unknown")
  endif()
  set_source_files_properties(report.cc PROPERTIES COMPILE_DEFINITIONS PANOPTES_GIT_DESCRIBE="${PANOPTES_GIT_DESCRIBE}")
  vtk_module_autoinit(TARGETS panoptes_validation MODULES ${VTK_LIBRARIES})
  list(APPEND PANOPTES_CLI_SOURCES cli/cmd_demo.cc cli/cmd_render.cc cli/cmd_generate.cc cli/cmd_simulate.cc cli/cmd_campaign.cc)
endif()

add_executable(panoptes ${PANOPTES_CLI_SOURCES})
target_link_libraries(panoptes PRIVATE panoptes::core panoptes::ros panoptes::hw CLI11::CLI11 opencv_videoio opencv_highgui)
if(PANOPTES_WITH_SIM)
  target_link_libraries(panoptes PRIVATE panoptes::validation MPI::MPI_CXX TBB::tbb)
  target_compile_definitions(panoptes PRIVATE PANOPTES_WITH_SIM=1)
endif()

if(PANOPTES_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
