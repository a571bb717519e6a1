#!/usr/bin/env bash
# Benchmark suite: renders every built-in synthetic scene x seeds (cached), runs
# process_dataset on each (or, while that tool does not exist, scores the ground truth
# itself as a check of the chain), scores each run with `evaluate`, and prints one table
# (scene x key metrics) plus the aggregate; writes OUT/suite.json and OUT/suite.md.
#
# usage: bench/suite.sh [--quick] [--no-imu] [--out DIR] [--scenes "a b"] [--seeds "1 2"]
#                       [--frames K] [--jobs 1|2] [--build] [--help]
#   --quick    one seed, at most $TWV_SUITE_QUICK_FRAMES frames (default 600) per scene
#   --no-imu   pass --no-imu to process_dataset (camera-height scale)
#   --out      output folder (default $BUILD_DIR/suite[_quick][_noimu])
#   --scenes   subset of scenes; --seeds: seed list (default "1 2")
#   --frames   cap on frames per scene (default: the scene's full length)
#   --jobs     parallel scenes, at most 2 (default 2)
#   --build    (re)build synth_walk, process_dataset and evaluate first (default: only if missing)
# Environment: TWV_BUILD_DIR (default build), TWV_SUITE_CACHE (default $BUILD_DIR/suite_cache),
#   TWV_SUITE_TIMEOUT (s per stage, default 1800), TWV_SUITE_PROCESS_ARGS (extra args for
#   process_dataset), TWV_JOBS (compile jobs when building, default 1), TWV_SUITE_ORACLE
#   (diagnostics: an --oracle-part of process_dataset, e.g. all; the tracked motion is then
#   replaced by each walk's ground truth, to bound what better odometry would give).
# Exit status: 0 if every scene ran and was scored, 1 if any scene FAILed, 2 on bad usage.
set -uo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
export PATH=/usr/bin:$PATH

BUILD_DIR=${TWV_BUILD_DIR:-build}
SCENES="street_head_wire park_torso_wire alley_two_wires side_wires_only no_wires dim_evening fast_walk demo"
SEEDS="1 2"
QUICK=0
NO_IMU=0
OUT=""
FRAMES=""
JOBS=2
FORCE_BUILD=0
TIMEOUT=${TWV_SUITE_TIMEOUT:-1800}

die() { echo "suite: $*" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) QUICK=1 ;;
    --no-imu) NO_IMU=1 ;;
    --out) [ $# -ge 2 ] || die "--out needs a value"; OUT=$2; shift ;;
    --scenes) [ $# -ge 2 ] || die "--scenes needs a value"; SCENES=$2; shift ;;
    --seeds) [ $# -ge 2 ] || die "--seeds needs a value"; SEEDS=$2; shift ;;
    --frames) [ $# -ge 2 ] || die "--frames needs a value"; FRAMES=$2; shift ;;
    --jobs) [ $# -ge 2 ] || die "--jobs needs a value"; JOBS=$2; shift ;;
    --build) FORCE_BUILD=1 ;;
    -h|--help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
  shift
done
[[ "$JOBS" =~ ^[12]$ ]] || die "--jobs must be 1 or 2 (the machine is shared)"
[ -z "$FRAMES" ] || [[ "$FRAMES" =~ ^[1-9][0-9]*$ ]] || die "--frames must be a positive integer"
[ -n "$SCENES" ] || die "--scenes is empty"
if [ "$QUICK" = 1 ]; then
  SEEDS=${SEEDS%% *}
  [ -n "$FRAMES" ] || FRAMES=${TWV_SUITE_QUICK_FRAMES:-600}
fi
if [ -z "$OUT" ]; then
  OUT=$BUILD_DIR/suite
  [ "$QUICK" = 1 ] && OUT=${OUT}_quick
  [ "$NO_IMU" = 1 ] && OUT=${OUT}_noimu
fi
CACHE=${TWV_SUITE_CACHE:-$BUILD_DIR/suite_cache}
BIN=$BUILD_DIR/devel/lib/thin_wire_vo

# ------------------------------------------------------------------ tools
build_target() {  # quietly; the log keeps the compiler output
  echo "suite: building $1 in $BUILD_DIR ..." >&2
  mkdir -p "$BUILD_DIR"
  TWV_BUILD_DIR=$BUILD_DIR TWV_JOBS=${TWV_JOBS:-1} ./scripts/build.sh "$1" > "$BUILD_DIR/suite_build_$1.log" 2>&1
}
for t in synth_walk evaluate process_dataset; do
  if [ "$FORCE_BUILD" = 1 ] || [ ! -x "$BIN/$t" ]; then
    if [ "$t" = process_dataset ] && [ ! -f src/tools/process_dataset.cpp ]; then continue; fi
    build_target "$t" || echo "suite: building $t failed (see $BUILD_DIR/suite_build_$t.log)" >&2
  fi
done
[ -x "$BIN/synth_walk" ] || die "synth_walk is not built ($BIN/synth_walk)"
[ -x "$BIN/evaluate" ] || die "evaluate is not built ($BIN/evaluate)"
MODE=process_dataset
if [ ! -x "$BIN/process_dataset" ]; then
  MODE=gt-check
  echo "suite: process_dataset not available: scoring the ground truth itself (chain check)" >&2
fi
for s in $SCENES; do
  "$BIN/synth_walk" --help | grep -qw -- "$s" || die "unknown scene '$s'"
done
# Code version of the renderer: the binary's hash (covers its sources and libraries).
SYNTH_KEY=$(sha256sum "$BIN/synth_walk" | cut -c1-16)

OUT=$(mkdir -p "$OUT" && cd "$OUT" && pwd)
mkdir -p "$CACHE" "$OUT/runs" "$OUT/logs"
CACHE=$(cd "$CACHE" && pwd)
BIN=$(cd "$BIN" && pwd)

# ------------------------------------------------------------------ one scene
# Writes RUN/status: "OK" or "FAIL <stage>: <reason>".
run_one() {
  local scene=$1 seed=$2
  local name=${scene}_s${seed}
  local key=${scene}_s${seed}_f${FRAMES:-full}_${SYNTH_KEY}
  local gt=$CACHE/$key run=$OUT/runs/$name log=$OUT/logs/$name
  rm -rf "$run"
  mkdir -p "$run"
  fail() { echo "FAIL $1" > "$run/status"; echo "suite: $name: FAIL $1" >&2; }
  # 1. render (cached; rendered into a temporary folder, renamed when complete)
  if [ ! -f "$gt/.complete" ] || [ ! -f "$gt/groundtruth.tum" ] || [ ! -f "$gt/walk.bag" ]; then
    local tmp=$gt.tmp.$$
    rm -rf "$tmp"
    local fr=()
    [ -n "$FRAMES" ] && fr=(--frames "$FRAMES")
    local t0=$SECONDS
    if ! timeout "$TIMEOUT" "$BIN/synth_walk" --scene "$scene" --seed "$seed" --out "$tmp" --bag \
        --no-sheet --quiet "${fr[@]}" > "$log.synth.log" 2>&1; then
      rm -rf "$tmp"
      fail "synth_walk: $(tail -n 1 "$log.synth.log")"
      return
    fi
    echo "$((SECONDS - t0))" > "$tmp/.render_s"
    touch "$tmp/.complete"
    rm -rf "$gt" && mv "$tmp" "$gt" || { rm -rf "$tmp"; }
    [ -f "$gt/.complete" ] || { fail "cache: could not store $gt"; return; }
  fi
  # 2. process
  if [ "$MODE" = process_dataset ]; then
    local input=$gt/walk.bag
    [ -f "$input" ] || input=$gt
    local extra=()
    [ "$NO_IMU" = 1 ] && extra+=(--no-imu)
    # shellcheck disable=SC2206
    [ -n "${TWV_SUITE_PROCESS_ARGS:-}" ] && extra+=(${TWV_SUITE_PROCESS_ARGS})
    [ -n "${TWV_SUITE_ORACLE:-}" ] &&
      extra+=(--oracle-motion "$gt/groundtruth.tum" --oracle-part "$TWV_SUITE_ORACLE")
    timeout "$TIMEOUT" "$BIN/process_dataset" --input "$input" --out "$run" "${extra[@]}" \
      > "$log.process.log" 2>&1
    local rc=$?
    if [ "$rc" -ne 0 ]; then
      # The progress bar uses carriage returns: keep the last real line.
      fail "process_dataset (rc $rc$([ "$rc" = 124 ] && echo ", timeout ${TIMEOUT} s")): $(tr '\r' '\n' < "$log.process.log" | grep -v '^ *$' | tail -n 1)"
      return
    fi
  else
    cp "$gt/groundtruth.tum" "$run/trajectory.tum"
    echo "t,id,level,distance,bearing,height,time_to_contact,confidence" > "$run/alerts.csv"
  fi
  # 3. score
  if ! timeout "$TIMEOUT" "$BIN/evaluate" --groundtruth "$gt" --run "$run" --json "$run/eval.json" \
      --plots "$run/plots" > "$log.eval.log" 2>&1; then
    fail "evaluate: $(tail -n 1 "$log.eval.log")"
    return
  fi
  echo OK > "$run/status"
  echo "suite: $name: OK" >&2
}

# ------------------------------------------------------------------ run, at most JOBS at a time
trap 'echo "suite: interrupted" >&2; for p in $(jobs -p); do kill "$p" 2>/dev/null; done; exit 130' INT TERM
T_START=$SECONDS
LIST=()
for scene in $SCENES; do
  for seed in $SEEDS; do
    LIST+=("${scene}_s${seed}")
    while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do wait -n; done
    echo "suite: $scene seed $seed ..." >&2
    run_one "$scene" "$seed" &
  done
done
wait

# ------------------------------------------------------------------ table
/usr/bin/python3 bench/suite/aggregate.py --out "$OUT" --mode "$MODE" --imu "$([ "$NO_IMU" = 1 ] && echo no || echo yes)" \
  --frames "${FRAMES:-full}" --synth-key "$SYNTH_KEY" --wall-s "$((SECONDS - T_START))" "${LIST[@]}"
