# sim: the synthetic world — Embree scene and renderer, sensor models, fixtures and trajectories.
panoptes_add_library(sim
  SOURCES radiometry.cc sensor_model.cc embree_scene.cc pixel_rays.cc renderer.cc target_poses.cc imu_trajectory.cc imu_simulator.cc rangefinder.cc lidar.cc
  PUBLIC_LINKS panoptes::core panoptes::scenes embree opencv_core opencv_imgproc
  PRIVATE_LINKS TBB::tbb)
