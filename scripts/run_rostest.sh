#!/usr/bin/env bash
# ctest wrapper for one rostest: run_rostest.sh BUILD_DIR FILE.test
set -eo pipefail
build=$1; test_file=$2
export PATH=/usr/bin:$PATH ROS_HOSTNAME=localhost
# shellcheck disable=SC1091
source "$build/devel/setup.bash"
export ROS_HOME=$(mktemp -d)
trap 'rm -rf "$ROS_HOME"' EXIT
exec rostest --text thin_wire_vo "$(basename "$test_file")"
