#!/usr/bin/env bash
# Installs every Debian 12 package panoptes needs. Idempotent: re-running is a no-op.
set -euo pipefail
PKGS=(
  build-essential cmake ninja-build ccache pkg-config
  libeigen3-dev libceres-dev libopencv-dev libembree-dev
  libvtk9-dev libtinygltf-dev libstb-dev libtbb-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev xvfb xauth python3
  x11-apps  # xwd: the live window's screenshot (e2e_cli_live)
  libopenmpi-dev openmpi-bin chromium
  libapriltag-dev  # Kalibr's AprilGrid (AprilTag 3 with the 2-bit border family)
  librosbag-storage-dev pluginlib-dev libboost-filesystem-dev  # ROS 1 bags without ROS (its .pc needs pluginlib's headers)
  iproute2 libaravis-dev libusb-1.0-0-dev  # iproute2: the two-camera test's namespace; libusb: aravis-0.8.pc requires it, libaravis-dev does not pull it in
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then exit 0; fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
