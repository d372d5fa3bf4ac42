# hw: real-rig drivers, each on its device's own protocol, and the emulators their tests (and
# `panoptes emulate`) run them against. Builds in the rig-side build: no simulator, Embree, VTK or
# tinygltf. Only what is listed in hw/README.md has landed.
# GigE Vision cameras through Aravis 0.8 (libaravis-dev; its .pc also requires libusb-1.0's).
find_package(PkgConfig REQUIRED)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
panoptes_add_library(hw
  SOURCES
    serial/serial_port.cc
    rangefinder/dimetix.cc
    emulators/dimetix_emulator.cc
    net/udp_socket.cc
    lidar/vlp16_udp.cc
    emulators/udp_replay.cc
    devices.cc
    device.cc
    live_source.cc
    tracker/opentrack.cc
    recorder.cc
    i2c/i2c_bus.cc
    imu/mpu9150.cc
    emulators/mpu9150_emulator.cc
    camera/aravis_camera.cc
    emulators/gv_fake_camera.cc
    camera/v4l2_camera.cc
    emulators/v4l2_fake.cc
    emulators/rig_emulator.cc
  PUBLIC_LINKS panoptes::core
  PRIVATE_LINKS Threads::Threads PkgConfig::ARAVIS yaml-cpp)
