#!/usr/bin/env bash
# Issue 6 end to end through ROS: renders two short walks (cached in BUILD/test_walks, keyed
# by the synth_walk binary), then runs test/ros/launch/wire_alerts.test on each: the `demo`
# walk (a 4.6 mm head-level wire, contact at ~9.3 s) must give a head-level alert whose
# distance decreases towards contact; 300 frames of `no_wires` must give no alert at all.
# Played lock-step (dataset_player ~lockstep_status): the same data flow as process_dataset,
# independent of the machine's load (paced playback dropped frames and made it flaky). In
# ctest as tool_test_wire_alerts_e2e. Exit status = number of failed cases.
# Usage: bench/e2e_wire_alerts.sh [BUILD_DIR (build)]
set -eo pipefail
BUILD=$(cd "${1:-$(dirname "$0")/../build}" && pwd)
BIN=$BUILD/devel/lib/thin_wire_vo
[ -x "$BIN/synth_walk" ] && [ -f "$BUILD/devel/setup.bash" ] || { echo "FAIL: build first ($BUILD)"; exit 1; }
export PATH=/usr/bin:$PATH ROS_HOSTNAME=localhost
KEY=$(sha1sum "$BIN/synth_walk" | cut -c1-12)
render() {  # scene frames -> folder
  local dir=$BUILD/test_walks/$1_$2_$KEY
  if [ ! -f "$dir/walk.bag" ]; then
    rm -rf "$BUILD/test_walks/$1_$2_"*
    "$BIN/synth_walk" --scene "$1" --seed 1 --frames "$2" --bag --out "$dir" --no-sheet --quiet >&2
  fi
  echo "$dir"
}
DEMO=$(render demo 300)
NOWIRES=$(render no_wires 300)
# shellcheck disable=SC1091
source "$BUILD/devel/setup.bash"
fails=0
for case in "$DEMO head" "$NOWIRES none"; do
  set -- $case
  export ROS_HOME=$(mktemp -d)
  if rostest thin_wire_vo wire_alerts.test walk:="$1" expect:="$2"; then
    echo "ok: wire_alerts expect=$2 ($(basename "$1"))"
  else
    echo "FAIL: wire_alerts expect=$2 ($(basename "$1"))"
    find "$ROS_HOME/test_results" -name '*.xml' -exec cat {} \; 2>/dev/null || true
    fails=$((fails + 1))
  fi
  rm -rf "$ROS_HOME"
done
exit $fails
