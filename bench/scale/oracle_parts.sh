#!/usr/bin/env bash
# Which part of the tracked motion drives the VO's scale drift (issues 4, 5): runs
# process_dataset --oracle-motion with each --oracle-part (none = closed loop, length,
# direction, rotation, all) on a few rendered suite walks and prints the map-scale wander of
# bench/scale/oracle_map_wander.py for each. The walks must have been rendered by
# bench/suite.sh (same TWV_SUITE_CACHE, default build/suite_cache).
# usage: bench/scale/oracle_parts.sh [OUT_DIR] [WALK...]
#   default walks: street_head_wire_s1 no_wires_s2 park_torso_wire_s3 alley_two_wires_s1
#   TWV_BUILD_DIR (default build), TWV_SUITE_PROCESS_ARGS (e.g. "--config F") as for suite.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${1:-/tmp/twv_oracle_parts}
shift || true
WALKS=("$@")
[ ${#WALKS[@]} -gt 0 ] || WALKS=(street_head_wire_s1 no_wires_s2 park_torso_wire_s3 alley_two_wires_s1)
BIN=${TWV_BUILD_DIR:-build}/devel/lib/thin_wire_vo/process_dataset
CACHE=${TWV_SUITE_CACHE:-build/suite_cache}
PY=/usr/bin/python3
[ -x "$BIN" ] || { echo "oracle_parts: $BIN missing: run ./scripts/build.sh process_dataset" >&2; exit 1; }
mkdir -p "$OUT"
for part in none length direction rotation all; do
  dirs=()
  for w in "${WALKS[@]}"; do
    d=$(ls -d "$CACHE/${w}"_ffull_* 2>/dev/null | head -1 || true)
    [ -n "$d" ] || { echo "oracle_parts: no render of $w in $CACHE: run bench/suite.sh first" >&2; exit 1; }
    # shellcheck disable=SC2086
    "$BIN" ${TWV_SUITE_PROCESS_ARGS:-} --input "$d/walk.bag" --out "$OUT/${part}_$w" --quiet \
      --oracle-motion "$d/groundtruth.tum" --oracle-part "$part" 2>/dev/null &
    dirs+=("$OUT/${part}_$w")
  done
  wait
  echo "== --oracle-part $part"
  "$PY" bench/scale/oracle_map_wander.py "${dirs[@]}"
done
