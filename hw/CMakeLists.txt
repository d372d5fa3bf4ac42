# hw: real-rig drivers, each on its device's own protocol, and the emulators their tests (and
# `panoptes emulate`) run them against. Builds in the rig-side build: no simulator, Embree, VTK or
# tinygltf. Only what is listed in hw/README.md has landed.
panoptes_add_library(hw
  SOURCES
    serial/serial_port.cc
    rangefinder/dimetix.cc
    emulators/dimetix_emulator.cc
    net/udp_socket.cc
    lidar/vlp16_udp.cc
    emulators/udp_replay.cc
  PUBLIC_LINKS panoptes::core
  PRIVATE_LINKS Threads::Threads)
