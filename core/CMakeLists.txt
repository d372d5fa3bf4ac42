# core: the algorithms a real rig runs. Never includes Embree, tinygltf, VTK or a device API.
panoptes_add_library(core
  SOURCES
    camera/brown_conrady.cc
    geometry/pose.cc
    calib/cam_imu_rotation.cc
    calib/camera_pair.cc
    calib/rig_extrinsics.cc
    calib/rig_calibration.cc
    calib/rangefinder_calibration.cc
    calib/lidar_camera.cc
    calib/chessboard.cc
    calib/aprilgrid.cc
    calib/board.cc
    calib/corner_refine.cc
    calib/intrinsics.cc
    calib/planar_target.cc
    estimation/covariance.cc
    estimation/pose_block.cc
    estimation/pose_covariance.cc
    estimation/solve.cc
    estimation/projection_uncertainty.cc
    imu/allan.cc
    imu/accel_calibration.cc
    imu/gyro_attitude.cc
    imu/record_checks.cc
    imu/turntable_pipeline.cc
    io/camera_yaml.cc
    io/columns.cc
    io/text_table.cc
    io/files.cc
    io/images.cc
    io/pcd.cc
    io/pcap.cc
    io/vlp16_packets.cc
    io/vlp16_pcap.cc
    io/vlp16_capture.cc
    io/results_json.cc
    io/rig_yaml.cc
    io/yaml_strict.cc
    io/dataset.cc
    io/dataset_check.cc
    io/dataset_source.cc
    rig/rig.cc
    rig/clock.cc
    pano/bilinear.cc
    pano/delaunay.cc
    pano/fusion.cc
    pano/registration.cc
    pano/registration_monitor.cc
    pano/replay.cc
    pano/roi_pipeline.cc
    pano/roi.cc
  PUBLIC_LINKS Eigen3::Eigen Ceres::ceres nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_calib3d opencv_imgcodecs opencv_flann opencv_video
  PRIVATE_LINKS TBB::tbb yaml-cpp apriltag)
# `#pragma omp simd` reductions in the Allan statistics (no OpenMP runtime is linked).
set_source_files_properties(imu/allan.cc PROPERTIES COMPILE_OPTIONS "-fopenmp-simd")
# The ROI's per-pixel loops take square roots of values known positive and convert only the
# samples they keep: without errno and without trapping floating point (the project enables no
# floating-point exception), GCC vectorises them; IEEE results are unchanged. Their AVX-512 and
# AVX2 clones give the baseline's results to the bit: no multiply-add is fused (GCC's default for
# C++ would fuse them where the clone's target has FMA).
set_source_files_properties(pano/roi.cc PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math;-ffp-contract=off")
# The ROI's sampler is cv::remap to the bit, 16-bit frames by float sums: none fused either.
set_source_files_properties(pano/bilinear.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")

# ROS 1 bags (issue 21): the bag container through Debian's librosbag-storage, the messages in
# the project's own codec; `panoptes dataset from-rosbag / to-rosbag`.
panoptes_add_library(ros
  SOURCES io/ros/ros_messages.cc io/ros/bag.cc io/ros/dataset_rosbag.cc
  PUBLIC_LINKS panoptes::core
  PRIVATE_LINKS rosbag_storage_debian yaml-cpp)
