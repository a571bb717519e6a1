#!/usr/bin/env bash
# README command 2: installs missing packages, builds into build/, runs every test (ctest).
# Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh
export ROS_HOSTNAME=localhost
ctest --test-dir build --output-on-failure --timeout 900 "$@"
