#!/usr/bin/env bash
# README command 1: the detector on the built-in demo walk, through the real ROS node.
#  1. installs missing packages and builds (first run only takes minutes);
#  2. renders the synthetic `demo` walk with ground truth (cached in build/demo_walk, or
#     $TWV_BUILD_DIR/demo_walk as scripts/build.sh);
#  3. replays it with a real ROS master (roslaunch replay.launch: dataset_player ->
#     thin_wire_vo nodelet), printing alerts as a person would hear them;
#  4. writes a report folder: trajectory top view with detected and true wires, alert
#     timeline, per-stage timing histogram, summary.json (evaluate vs ground truth).
# Options: --offline (process_dataset instead of the ROS replay), --rate R (default 1.0).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
MODE=ros
RATE=1.0
while [ $# -gt 0 ]; do
  case "$1" in
    --offline) MODE=offline; shift ;;
    --rate) RATE="$2"; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "demo.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done

./scripts/setup.sh
./scripts/build.sh
BUILD=$ROOT/${TWV_BUILD_DIR:-build}  # as scripts/build.sh
BIN=$BUILD/devel/lib/thin_wire_vo
export PATH=/usr/bin:$PATH ROS_HOSTNAME=localhost

WALK=$BUILD/demo_walk
STAMP_FILE=$WALK/.rendered_by
KEY=$(sha1sum "$BIN/synth_walk" | cut -c1-12)
if [ ! -f "$WALK/walk.bag" ] || [ "$(cat "$STAMP_FILE" 2>/dev/null)" != "$KEY" ]; then
  echo "== rendering the demo walk (synth_walk --scene demo --seed 1)"
  rm -rf "$WALK"
  "$BIN/synth_walk" --scene demo --seed 1 --out "$WALK"
  echo "$KEY" > "$STAMP_FILE"
else
  echo "== demo walk cached in $WALK"
fi

REPORT=$BUILD/demo_report
RUN=$REPORT/run
rm -rf "$REPORT"
mkdir -p "$RUN"
T0=$(date +%s)
if [ "$MODE" = ros ]; then
  echo "== replaying through the ROS node (roslaunch thin_wire_vo replay.launch)"
  # setup.bash reads unset variables (ROS_DISTRO): not under set -u.
  set +u
  # shellcheck disable=SC1091
  source "$BUILD/devel/setup.bash"
  set -u
  export ROS_HOME=$REPORT/ros_home ROS_MASTER_URI=http://localhost:11391
  roscore -p 11391 > "$REPORT/roscore.log" 2>&1 &
  CORE=$!
  trap 'kill $CORE 2>/dev/null || true' EXIT
  for _ in $(seq 50); do rostopic list >/dev/null 2>&1 && break; sleep 0.2; done
  roslaunch thin_wire_vo replay.launch input:="$WALK/walk.bag" rate:="$RATE" \
    record_dir:="$RUN" output:=log 2>&1 | grep --line-buffered -E "WIRE|clear|STALLED|ERROR" || true
  kill $CORE 2>/dev/null || true
  wait $CORE 2>/dev/null || true
  trap - EXIT
else
  echo "== processing offline (process_dataset)"
  "$BIN/process_dataset" --input "$WALK/walk.bag" --out "$RUN"
fi
echo "== replay took $(( $(date +%s) - T0 )) s"

"$BIN/evaluate" --groundtruth "$WALK" --run "$RUN" --json "$REPORT/summary.json" \
  --plots "$REPORT" | tee "$REPORT/evaluation.txt"
/usr/bin/python3 scripts/plot_timing.py "$RUN/timing.csv" "$REPORT/timing_histogram.png" || true
cp "$WALK/contact_sheet.png" "$REPORT/" 2>/dev/null || true
echo
echo "Report: $REPORT"
ls "$REPORT"
