# Every dependency is a Debian 12 package installed by .ci/install-deps.sh; nothing is vendored.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.0 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d imgcodecs)
find_package(TBB REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
if(PANOPTES_WITH_SIM)
  find_package(embree 3 REQUIRED)
  find_package(TinyGLTF REQUIRED)
  find_package(VTK REQUIRED COMPONENTS
    ChartsCore CommonCore CommonDataModel IOImage InteractionStyle RenderingContext2D RenderingContextOpenGL2
    RenderingCore RenderingFreeType RenderingOpenGL2 ViewsContext2D)
  # Campaigns distribute their trials over MPI ranks (OpenMPI: libopenmpi-dev, openmpi-bin).
  find_package(MPI REQUIRED COMPONENTS CXX)
endif()
if(PANOPTES_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(PANOPTES_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
# ROS 1 bags (core/io/ros): Debian's librosbag-storage-dev without a ROS installation. Its
# pkg-config file requires a pluginlib .pc that Debian does not ship, so the target is made here:
# the include folders its headers reach (pluginlib-dev, libboost-filesystem-dev) and its libraries.
find_path(ROSBAG_STORAGE_INCLUDE_DIR rosbag/bag.h REQUIRED)
find_library(ROSBAG_STORAGE_LIBRARY rosbag_storage REQUIRED)
add_library(rosbag_storage_debian INTERFACE)
target_include_directories(rosbag_storage_debian SYSTEM INTERFACE ${ROSBAG_STORAGE_INCLUDE_DIR}
  /usr/include/pluginlib /usr/include/class_loader /usr/include/rcutils /usr/include/rcpputils
  /usr/include/ament_index_cpp /usr/include/tinyxml2)
target_link_libraries(rosbag_storage_debian INTERFACE ${ROSBAG_STORAGE_LIBRARY} roscpp_serialization cpp_common rostime
  boost_filesystem console_bridge)
