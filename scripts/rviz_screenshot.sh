#!/usr/bin/env bash
# Screenshot of rviz (rviz/thin_wire_vo.rviz) on the demo replay, under xvfb-run.
#   scripts/rviz_screenshot.sh [--out PNG] [--walk BAG|DIR] [--after S] [--rate R] [--config RVIZ]
#  1. takes the demo walk cached by demo.sh (build/demo_walk) or renders a 9 s one
#     (synth_walk --scene demo --seed 1 --frames 270, cached in $BUILD/rviz_walk);
#  2. starts a ROS master and replays the walk through the detector (replay.launch, looped);
#  3. under xvfb-run opens rviz with the config, waits until edges, path, debug image and tf
#     have arrived and rendered (+ --after S seconds of data), saves the screenshot
#     (default build/rviz_screenshot.png) and prints every display's status;
#  4. exits non-zero if any display reports an error (Status: Error), if rviz logs an
#     [ERROR]/[FATAL] line, or if the topics never deliver.
# Needs a build (scripts/build.sh; $TWV_BUILD_DIR, default build/) with the detector,
# dataset_player and synth_walk, and the Debian packages of scripts/setup.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
BUILD=${TWV_BUILD_DIR:-build}
BUILD=$(cd "$BUILD" && pwd)
OUT=$ROOT/build/rviz_screenshot.png
WALK=""
AFTER=6
RATE=1.0
CONFIG=$ROOT/rviz/thin_wire_vo.rviz
while [ $# -gt 0 ]; do
  case "$1" in
    --out) OUT=$(realpath -m "$2"); shift 2 ;;
    --walk) WALK=$(realpath "$2"); shift 2 ;;
    --after) AFTER=$2; shift 2 ;;
    --rate) RATE=$2; shift 2 ;;
    --config) CONFIG=$(realpath "$2"); shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "rviz_screenshot.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
BIN=$BUILD/devel/lib/thin_wire_vo
for f in "$BIN/dataset_player" "$BIN/synth_walk" "$BUILD/devel/lib/libthin_wire_vo_nodelet.so"; do
  [ -e "$f" ] || { echo "rviz_screenshot.sh: $f missing (run scripts/build.sh)" >&2; exit 2; }
done
for c in xvfb-run import; do
  command -v $c > /dev/null || { echo "rviz_screenshot.sh: $c missing (run scripts/setup.sh)" >&2; exit 2; }
done
/usr/bin/python3 -c "from rviz import bindings" 2> /dev/null \
  || { echo "rviz_screenshot.sh: python3-rviz missing (run scripts/setup.sh)" >&2; exit 2; }
export PATH=/usr/bin:$PATH ROS_HOSTNAME=localhost
mkdir -p "$(dirname "$OUT")"
T0=$(date +%s)

if [ -z "$WALK" ]; then
  if [ -f "$ROOT/build/demo_walk/walk.bag" ]; then
    WALK=$ROOT/build/demo_walk/walk.bag
  else
    WALK_DIR=$BUILD/rviz_walk
    KEY=$(sha1sum "$BIN/synth_walk" | cut -c1-12)
    if [ ! -f "$WALK_DIR/walk.bag" ] || [ "$(cat "$WALK_DIR/.rendered_by" 2>/dev/null)" != "$KEY" ]; then
      echo "== rendering a 9 s demo walk (synth_walk --scene demo --seed 1 --frames 270)"
      rm -rf "$WALK_DIR"
      "$BIN/synth_walk" --scene demo --seed 1 --frames 270 --bag --no-sheet --quiet --out "$WALK_DIR"
      echo "$KEY" > "$WALK_DIR/.rendered_by"
    fi
    WALK=$WALK_DIR/walk.bag
  fi
fi
echo "== walk: $WALK"

WORK=$(mktemp -d)
CORE=""
LAUNCH=""
cleanup() {
  [ -n "$LAUNCH" ] && kill -INT "$LAUNCH" 2>/dev/null && wait "$LAUNCH" 2>/dev/null
  [ -n "$CORE" ] && kill "$CORE" 2>/dev/null && wait "$CORE" 2>/dev/null
  rm -rf "$WORK"
}
trap cleanup EXIT
set +u
# shellcheck disable=SC1091
source "$BUILD/devel/setup.bash"
set -u
PORT=$((20000 + RANDOM % 20000))
export ROS_MASTER_URI=http://localhost:$PORT ROS_HOME=$WORK/ros_home
roscore -p "$PORT" > "$WORK/roscore.log" 2>&1 &
CORE=$!
for _ in $(seq 100); do
  /usr/bin/python3 -c "import rosgraph,sys; sys.exit(0 if rosgraph.is_master_online() else 1)" 2>/dev/null && break
  sleep 0.2
done
echo "== replaying through the detector (replay.launch, looped, rate $RATE)"
roslaunch thin_wire_vo replay.launch input:="$WALK" loop:=true rate:="$RATE" print_alerts:=false \
  output:=log > "$WORK/replay.log" 2>&1 &
LAUNCH=$!

echo "== rviz under xvfb-run ($CONFIG)"
rc=0
xvfb-run -a -s "-screen 0 1400x900x24" /usr/bin/python3 "$ROOT/scripts/rviz_capture.py" \
  --config "$CONFIG" --out "$OUT" --after "$AFTER" > "$WORK/rviz.log" 2>&1 || rc=$?
grep "^\[rviz_capture\]\|^  " "$WORK/rviz.log" || true
# rviz's own error lines (rosconsole); rospack's note about 'media_export' is harmless.
if grep -E "\[ (ERROR|FATAL)\]|^\[(ERROR|FATAL)\]" "$WORK/rviz.log" > "$WORK/errors.txt"; then
  echo "== rviz logged errors:"
  cat "$WORK/errors.txt"
  rc=1
fi
if ! kill -0 "$LAUNCH" 2>/dev/null; then
  echo "== the replay stopped early:"
  tail -5 "$WORK/replay.log"
  rc=1
fi
echo "== took $(( $(date +%s) - T0 )) s"
if [ $rc -ne 0 ]; then
  echo "rviz_screenshot.sh: FAILED (rviz log: see above)" >&2
  exit $rc
fi
echo "Screenshot: $OUT"
