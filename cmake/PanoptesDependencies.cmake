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
