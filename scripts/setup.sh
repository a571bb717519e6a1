#!/usr/bin/env bash
# Installs every Debian package thin_wire_vo needs (idempotent: only missing ones).
# Used by demo.sh and test.sh; safe to run repeatedly.
set -euo pipefail
PKGS=(
  build-essential cmake pkg-config catkin
  libroscpp-dev libnodeletlib-dev libnodeletlib-tools
  libcv-bridge-dev libimage-transport-dev libtf2-ros-dev libtf2-dev libtf2-eigen-dev
  libtf2-geometry-msgs-dev libsensor-msgs-dev libgeometry-msgs-dev libnav-msgs-dev
  libvisualization-msgs-dev libstd-msgs-dev libstd-srvs-dev libdiagnostic-updater-dev
  libcamera-info-manager-dev libimage-geometry-dev
  ros-std-msgs ros-std-srvs ros-sensor-msgs ros-geometry-msgs ros-nav-msgs
  ros-visualization-msgs ros-diagnostic-msgs
  ros-message-generation ros-message-runtime librosbag-dev librosbag-storage-dev
  python3-rosbag python3-sensor-msgs python3-geometry-msgs python3-nav-msgs python3-std-msgs
  python3-roslaunch python3-rostest python3-rostopic python3-rosnode python3-rosmsg
  python3-rospy python3-numpy python3-yaml python3-matplotlib python3-opencv
  python3-diagnostic-msgs python3-std-srvs python3-tf2-msgs python3-visualization-msgs
  librostest-dev rosbash
  libeigen3-dev libopencv-dev libgtest-dev libgmock-dev libbenchmark-dev libyaml-cpp-dev
  clang libclang-rt-14-dev
  libasound2-dev
  rviz python3-rviz python3-python-qt-binding python3-pyqt5 xvfb xauth imagemagick libgl1-mesa-dri
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "[setup] all ${#PKGS[@]} packages present"
  exit 0
fi
echo "[setup] installing ${#missing[@]} missing packages: ${missing[*]}"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "[setup] done"
