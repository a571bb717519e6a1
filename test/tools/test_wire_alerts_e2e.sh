#!/usr/bin/env bash
# Issue 6 end to end through ROS (bench/e2e_wire_alerts.sh): the rendered `demo` walk must
# give a head-level alert whose distance decreases towards contact, 300 frames of
# `no_wires` no alert at all. Played lock-step (each image waits for the detector's ~status), so
# the run does not depend on the machine's load.
# usage: test_wire_alerts_e2e.sh BUILD_DIR
set -uo pipefail
BUILD=${1:?usage: test_wire_alerts_e2e.sh BUILD_DIR}
HERE="$(cd "$(dirname "$0")" && pwd)"
exec "$HERE/../../bench/e2e_wire_alerts.sh" "$BUILD"
