#!/usr/bin/env bash
# Configures and builds the package into ./build (idempotent). Usage: scripts/build.sh [target...]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${TWV_BUILD_DIR:-build}
JOBS=${TWV_JOBS:-$(nproc)}
# A pyenv python3 may come first on PATH: pin Debian's, which has catkin_pkg.
export PATH=/usr/bin:$PATH
# Always (re)configure: cheap, and picks up tools/tests added since the last run.
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 \
  -DCATKIN_ENABLE_TESTING=ON > "$BUILD_DIR.configure.log" 2>&1 || { cat "$BUILD_DIR.configure.log"; exit 1; }
if [ $# -gt 0 ]; then
  for t in "$@"; do cmake --build "$BUILD_DIR" -j"$JOBS" --target "$t"; done
else
  cmake --build "$BUILD_DIR" -j"$JOBS"
fi
