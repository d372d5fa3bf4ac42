# Unit tests (label "unit", seconds) mirror the source tree; end-to-end tests are labelled "e2e".
panoptes_add_test(core_tests
  SOURCES core/brown_conrady_test.cc core/intrinsics_test.cc core/planar_target_test.cc core/camera_yaml_test.cc core/allan_test.cc core/accel_calibration_test.cc core/gyro_attitude_test.cc core/large_buffer_test.cc core/counter_rng_test.cc core/columns_test.cc core/board_fit_test.cc core/real_chessboard_test.cc core/thermal_like_chessboard_test.cc core/estimation_test.cc core/rig_test.cc core/cam_imu_rotation_test.cc core/rig_yaml_test.cc core/camera_pair_test.cc core/rig_extrinsics_test.cc core/rangefinder_calibration_test.cc core/lidar_camera_test.cc core/pcd_test.cc core/vlp16_pcap_test.cc core/vlp16_capture_test.cc core/aprilgrid_test.cc core/board_test.cc core/dataset_test.cc core/clock_test.cc core/dataset_source_test.cc core/roi_test.cc core/pano_display_test.cc core/registration_monitor_test.cc core/statistics_test.cc core/bilinear_test.cc core/delaunay_test.cc
  LINKS panoptes::core Ceres::ceres)
panoptes_add_test(hw_tests
  SOURCES hw/dimetix_test.cc hw/vlp16_udp_test.cc hw/devices_test.cc hw/device_test.cc hw/recorder_test.cc hw/mpu9150_test.cc hw/aravis_camera_test.cc hw/v4l2_camera_test.cc hw/rig_emulator_test.cc hw/live_source_test.cc
  LINKS panoptes::hw)
# Two fake GigE Vision cameras need two loopback addresses: in a private network namespace (a user
# namespace maps root where the runner is not), lo gets 127.0.0.2 beside 127.0.0.1; the machine's
# own interfaces are never touched.
add_test(NAME hw_two_cameras_netns COMMAND unshare --map-root-user --net sh -c
  "ip link set lo up && ip addr add 127.0.0.2/8 dev lo && exec $<TARGET_FILE:hw_tests> --gtest_filter=AravisCamera.ASecondCamera*")
set_tests_properties(hw_two_cameras_netns PROPERTIES LABELS unit TIMEOUT 60 ENVIRONMENT PANOPTES_REQUIRE_SECOND_LOOPBACK=1)
# RigEmulator's two cameras on 127.0.0.2 and .3 (and the lidar on .4, bindable anywhere in 127/8).
add_test(NAME hw_rig_emulator_netns COMMAND unshare --map-root-user --net sh -c
  "ip link set lo up && ip addr add 127.0.0.2/8 dev lo && ip addr add 127.0.0.3/8 dev lo && exec $<TARGET_FILE:hw_tests> --gtest_filter=RigEmulator*")
# Real-time: every stamp within a few ms of its send, so alone (RUN_SERIAL), not beside core_tests.
set_tests_properties(hw_rig_emulator_netns PROPERTIES LABELS unit TIMEOUT 60 RUN_SERIAL ON ENVIRONMENT PANOPTES_REQUIRE_RIG_LOOPBACK=1)
add_test(NAME e2e_cli_rig COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_rig_test.sh $<TARGET_FILE:panoptes> ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e_cli_rig PROPERTIES LABELS e2e TIMEOUT 300)
add_test(NAME cli_record COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_record_test.sh $<TARGET_FILE:panoptes> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_record PROPERTIES LABELS unit TIMEOUT 120)
panoptes_add_test(rosbag_tests
  SOURCES core/rosbag_test.cc
  LINKS panoptes::ros)
if(NOT PANOPTES_WITH_SIM)
  return()
endif()

add_test(NAME readme_headline_bounds COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/readme_bounds_test.sh $<TARGET_FILE:panoptes> ${PROJECT_SOURCE_DIR})
set_tests_properties(readme_headline_bounds PROPERTIES LABELS unit TIMEOUT 60)
panoptes_add_test(scenes_tests
  SOURCES scenes/gltf_loader_test.cc scenes/target_generator_test.cc scenes/city_generator_test.cc scenes/gltf_fuzz_test.cc
  LINKS panoptes::scenes nlohmann_json::nlohmann_json)
panoptes_add_test(validation_tests
  SOURCES validation/campaign_test.cc validation/campaign_run_test.cc validation/plots_test.cc validation/flight_source_test.cc validation/report_test.cc validation/scenario_test.cc
  LINKS panoptes::validation)
panoptes_add_test(sim_tests
  SOURCES sim/renderer_test.cc sim/imu_simulator_test.cc sim/rangefinder_test.cc sim/lidar_test.cc
  LINKS panoptes::sim)

panoptes_add_test(e2e_intrinsics_acceptance
  SOURCES e2e/intrinsics_acceptance_test.cc e2e/rig_acceptance_test.cc
  LINKS panoptes::validation
  LABELS e2e TIMEOUT 1200)
add_test(NAME e2e_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_test.sh $<TARGET_FILE:panoptes> ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e_cli PROPERTIES LABELS e2e TIMEOUT 600)
add_test(NAME e2e_cli_rig_dataset COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_rig_dataset_test.sh $<TARGET_FILE:panoptes> ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e_cli_rig_dataset PROPERTIES LABELS e2e TIMEOUT 900)
add_test(NAME e2e_cli_emulate COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_emulate_test.sh $<TARGET_FILE:panoptes> ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e_cli_emulate PROPERTIES LABELS e2e TIMEOUT 300 SKIP_RETURN_CODE 77)
# Issue 19's acceptance: simulate rig -> emulate -> record every sequence -> calibrate rig (about
# 15 min: the sequences are recorded at their own pace, 5 min of it the IMU's accel sequence).
add_test(NAME e2e_rig_chain COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/rig_chain_test.sh $<TARGET_FILE:panoptes> ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e_rig_chain PROPERTIES LABELS e2e TIMEOUT 1800)
add_test(NAME e2e_cli_pano COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_pano_test.sh $<TARGET_FILE:panoptes> ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e_cli_pano PROPERTIES LABELS e2e TIMEOUT 600)
find_program(XVFB_RUN xvfb-run)
if(XVFB_RUN)
  add_test(NAME plots_under_xvfb COMMAND ${XVFB_RUN} -a $<TARGET_FILE:validation_tests> --gtest_filter=Plots.*)
  set_tests_properties(plots_under_xvfb PROPERTIES LABELS unit TIMEOUT 300)
  # Issue 20: emulate a simulated flight, `live` on it in a window under Xvfb (about 1 min).
  add_test(NAME e2e_cli_live COMMAND ${XVFB_RUN} -a ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_live_test.sh $<TARGET_FILE:panoptes> ${PROJECT_SOURCE_DIR})
  set_tests_properties(e2e_cli_live PROPERTIES LABELS e2e TIMEOUT 600 SKIP_RETURN_CODE 77)
  if(PANOPTES_SANITIZE)
    # Mesa's llvmpipe (the renderer under Xvfb) leaves allocations made from its JIT-compiled
    # shaders, which LeakSanitizer cannot attribute (<unknown module>) and so cannot suppress:
    # leak detection is off for this test alone; its memory errors are still fatal.
    set_tests_properties(plots_under_xvfb PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endif()
  add_test(NAME e2e_demo_quick COMMAND ${XVFB_RUN} -a ${CMAKE_CURRENT_SOURCE_DIR}/e2e/demo_test.sh $<TARGET_FILE:panoptes>)
  set_tests_properties(e2e_demo_quick PROPERTIES LABELS e2e TIMEOUT 900 ENVIRONMENT TEST_OUTPUT_DIR=${CMAKE_CURRENT_BINARY_DIR})
  add_test(NAME e2e_campaign COMMAND ${XVFB_RUN} -a ${CMAKE_CURRENT_SOURCE_DIR}/e2e/campaign_test.sh $<TARGET_FILE:panoptes>
                                     ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE})
  set_tests_properties(e2e_campaign PROPERTIES LABELS e2e TIMEOUT 1200 ENVIRONMENT TEST_OUTPUT_DIR=${CMAKE_CURRENT_BINARY_DIR})
else()
  # Never silently absent: reported as skipped, with the reason.
  add_test(NAME e2e_demo_quick COMMAND sh -c "echo 'e2e_demo_quick SKIPPED: xvfb-run not found (apt-get install xvfb xauth); the demo plots need an X display'; exit 77")
  set_tests_properties(e2e_demo_quick PROPERTIES LABELS e2e SKIP_RETURN_CODE 77)
endif()
panoptes_add_test(e2e_imu_stage
  SOURCES e2e/imu_stage_test.cc
  LINKS panoptes::validation
  LABELS e2e TIMEOUT 600)
panoptes_add_test(e2e_allan_monte_carlo
  SOURCES e2e/allan_monte_carlo_test.cc
  LINKS panoptes::sim
  LABELS e2e TIMEOUT 600)
panoptes_add_test(e2e_pano_stage
  SOURCES e2e/pano_stage_test.cc
  LINKS panoptes::validation
  LABELS e2e TIMEOUT 600)
