#!/usr/bin/env bash
# Memory benchmark: replays a walk in a loop through the real detector nodelet
# (roslaunch replay.launch loop:=true) for MINUTES of wall time and samples the resident
# set size (VmRSS) of the process hosting the detector every STEP seconds. Prints the
# samples, the RSS after warm-up, at the end, and the drift per minute. The loop restarts
# the stamps, so every lap also exercises the "timestamp went backwards" reset.
#
# usage: bench/memory_loop.sh [--minutes M (10)] [--step S (30)] [--rate R (1.0)]
#                             [--input PATH (build/demo_walk/walk.bag)] [--no-imu]
# Environment: TWV_BUILD_DIR (default build). Needs a built package (scripts/build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
BUILD_DIR=${TWV_BUILD_DIR:-build}
MINUTES=10
STEP=30
RATE=1.0
INPUT=$ROOT/$BUILD_DIR/demo_walk/walk.bag
USE_IMU=true
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) MINUTES="$2"; shift 2 ;;
    --step) STEP="$2"; shift 2 ;;
    --rate) RATE="$2"; shift 2 ;;
    --input) INPUT="$2"; shift 2 ;;
    --no-imu) USE_IMU=false; shift ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "memory_loop: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
[ -e "$INPUT" ] || { echo "memory_loop: no input $INPUT (run scripts/demo.sh once, or pass --input)" >&2; exit 2; }

export PATH=/usr/bin:$PATH ROS_HOSTNAME=localhost
# setup.bash reads unset variables (ROS_DISTRO): not under set -u.
set +u
# shellcheck disable=SC1091
source "$ROOT/$BUILD_DIR/devel/setup.bash"
set -u
PORT=$((11500 + RANDOM % 400))
export ROS_MASTER_URI=http://localhost:$PORT ROS_HOME=$(mktemp -d)
LOG=$ROS_HOME/launch.log
roscore -p "$PORT" > "$ROS_HOME/roscore.log" 2>&1 &
CORE=$!
cleanup() {
  [ -n "${LAUNCH:-}" ] && kill -INT "$LAUNCH" 2>/dev/null || true
  sleep 2
  kill "$CORE" 2>/dev/null || true
  wait 2>/dev/null || true
}
trap cleanup EXIT
for _ in $(seq 50); do rostopic list >/dev/null 2>&1 && break; sleep 0.2; done
roslaunch thin_wire_vo replay.launch input:="$INPUT" rate:="$RATE" loop:=true \
  use_imu:="$USE_IMU" print_alerts:=false output:=log > "$LOG" 2>&1 &
LAUNCH=$!

# The detector runs in a nodelet manager (or the standalone node): the process whose
# command line names the thin_wire_vo nodelet manager or node.
PID=""
for _ in $(seq 100); do
  PID=$(pgrep -f "__name:=(thin_wire_vo_manager|thin_wire_vo)( |$)" | head -1 || true)
  [ -n "$PID" ] && break
  sleep 0.2
done
[ -n "$PID" ] || { echo "memory_loop: detector process not found; see $LOG" >&2; exit 1; }
echo "memory_loop: detector pid $PID ($(tr '\0' ' ' < /proc/$PID/cmdline | cut -c1-100)...)"
echo "memory_loop: input $INPUT, rate $RATE, $MINUTES min, sample every $STEP s"

rss_kb() { awk '/^VmRSS:/ {print $2}' "/proc/$PID/status" 2>/dev/null || echo 0; }
T_END=$(( $(date +%s) + MINUTES * 60 ))
T0=$(date +%s)
SAMPLES=()
printf "%8s %10s\n" "t_s" "rss_MB"
while [ "$(date +%s)" -lt "$T_END" ]; do
  kill -0 "$PID" 2>/dev/null || { echo "memory_loop: detector exited; see $LOG" >&2; exit 1; }
  R=$(rss_kb)
  SAMPLES+=("$(( $(date +%s) - T0 )) $R")
  printf "%8d %10.1f\n" "$(( $(date +%s) - T0 ))" "$(echo "$R / 1024" | bc -l)"
  sleep "$STEP"
done
printf '%s\n' "${SAMPLES[@]}" | awk -v minutes="$MINUTES" '
  { t[NR] = $1; r[NR] = $2 }
  END {
    w = (NR >= 3) ? 2 : 1;   # after warm-up: the second sample
    if (NR < 2) { print "memory_loop: too few samples"; exit 1 }
    max = 0; for (i = w; i <= NR; i++) if (r[i] > max) max = r[i]
    drift = (r[NR] - r[w]) / 1024.0
    mins = (t[NR] - t[w]) / 60.0
    printf "RSS after warm-up %.1f MB, at the end %.1f MB, max %.1f MB; drift %+.2f MB over %.1f min (%+.3f MB/min)\n",
           r[w] / 1024.0, r[NR] / 1024.0, max / 1024.0, drift, mins, (mins > 0 ? drift / mins : 0)
  }'
