#!/usr/bin/env bash
# ctest wrapper for one rostest: run_rostest.sh BUILD_DIR FILE.test
# Exits non-zero when any test case fails. rostest's --text mode is NOT used: with it,
# rostest cannot read the test node's results and exits 0 even when test cases fail. On a
# failure the JUnit results of the test nodes are printed, so ctest's log shows why.
set -eo pipefail
build=$1; test_file=$2
if [ -z "$build" ] || [ -z "$test_file" ]; then
  echo "usage: $0 BUILD_DIR FILE.test" >&2; exit 2
fi
[ -f "$build/devel/setup.bash" ] || { echo "run_rostest: $build/devel/setup.bash missing (build first)" >&2; exit 2; }
export PATH=/usr/bin:$PATH ROS_HOSTNAME=localhost
# shellcheck disable=SC1091
source "$build/devel/setup.bash"
export ROS_HOME=$(mktemp -d)
trap 'rm -rf "$ROS_HOME"' EXIT
rc=0
rostest thin_wire_vo "$(basename "$test_file")" || rc=$?
if [ "$rc" -ne 0 ]; then
  echo "---- rostest failed (exit $rc); test results:" >&2
  find "$ROS_HOME/test_results" -name '*.xml' -print -exec cat {} \; >&2 2>/dev/null || true
fi
exit "$rc"
