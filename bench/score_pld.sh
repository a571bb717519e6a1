#!/usr/bin/env bash
# Scores edge_image (2D wire-candidate masks) on the PLD-UAV urban test photos with the
# shared boundary scorer (BSDS-style P/R/F at 0.0075 x image diagonal, counts summed).
# usage: bench/score_pld.sh [BUILD_DIR] [--config YAML] [--keep DIR]
#   BUILD_DIR defaults to ./build; the masks go to a temp dir unless --keep is given.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-$ROOT/build}"
[ $# -gt 0 ] && shift
CONFIG=""
KEEP=""
while [ $# -gt 0 ]; do
  case "$1" in
    --config) CONFIG="$2"; shift 2 ;;
    --keep) KEEP="$2"; shift 2 ;;
    *) echo "score_pld.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
DATA="${TWV_PLD_DIR:-$ROOT/../shared/data/pld_uav_pldu}"
SCORER="${TWV_SCORER:-$ROOT/../shared/tools/score_boundaries.py}"
if [ ! -d "$DATA/images" ] || [ ! -d "$DATA/boundaries" ]; then
  echo "score_pld.sh: SKIPPED, no PLD-UAV data at $DATA"; exit 0
fi
if [ ! -f "$SCORER" ]; then
  echo "score_pld.sh: SKIPPED, no scorer at $SCORER"; exit 0
fi
TOOL="$(find "$BUILD" -type f -name edge_image -perm -u+x | head -n1)"
if [ -z "$TOOL" ]; then
  echo "score_pld.sh: edge_image not found under $BUILD (build it first)" >&2; exit 1
fi
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
# The scorer calls TOOL --input IMG --output MASK; a wrapper adds the config if any.
WRAP="$TMP/edge_image_wrapper"
if [ -n "$CONFIG" ]; then
  CONFIG="$(cd "$(dirname "$CONFIG")" && pwd)/$(basename "$CONFIG")"
  printf '#!/bin/sh\nexec "%s" --config "%s" "$@" 2>/dev/null\n' "$TOOL" "$CONFIG" > "$WRAP"
else
  printf '#!/bin/sh\nexec "%s" "$@" 2>/dev/null\n' "$TOOL" > "$WRAP"
fi
chmod +x "$WRAP"
OUT="${KEEP:-$TMP/masks}"
/usr/bin/python3 "$SCORER" "$WRAP" "$DATA/images" "$DATA/boundaries" --keep "$OUT"
