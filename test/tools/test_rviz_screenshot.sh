#!/usr/bin/env bash
# scripts/rviz_screenshot.sh on the demo replay: exit 0, a 1400x900 PNG that is not blank,
# every display Ok; and a config whose fixed frame does not exist makes it fail.
# Skipped when BUILD_DIR has no detector nodelet (tool-only build dirs).
# usage: test_rviz_screenshot.sh BUILD_DIR
set -uo pipefail
BUILD=${1:?usage: test_rviz_screenshot.sh BUILD_DIR}
BUILD=$(cd "$BUILD" && pwd)
SRC="$(cd "$(dirname "$0")/../.." && pwd)"
if [ ! -f "$BUILD/devel/lib/libthin_wire_vo_nodelet.so" ] || [ ! -x "$BUILD/devel/lib/thin_wire_vo/dataset_player" ]; then
  echo "skip: detector or dataset_player not built in $BUILD"
  exit 0
fi
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
PASS=0
FAIL=0
ok() { PASS=$((PASS + 1)); echo "ok   $*"; }
bad() { FAIL=$((FAIL + 1)); echo "FAIL $*"; }

TWV_BUILD_DIR=$BUILD "$SRC/scripts/rviz_screenshot.sh" --out "$TMP/shot.png" --after 3 > "$TMP/log" 2>&1
rc=$?
[ $rc -eq 0 ] && ok "rviz_screenshot.sh exit 0 ($(grep -o "took .*" "$TMP/log"))" || bad "rviz_screenshot.sh exit $rc: $(tail -15 "$TMP/log")"
/usr/bin/python3 - "$TMP/shot.png" <<'PY'
import sys
import cv2
img = cv2.imread(sys.argv[1])
assert img is not None, "no PNG"
assert img.shape[:2] == (900, 1400), img.shape
view = img[100:850, 380:1380]          # the 3D view
assert view.std() > 10, "3D view is blank (std %.1f)" % view.std()
print("     PNG %dx%d, 3D view std %.1f" % (img.shape[1], img.shape[0], view.std()))
PY
[ $? -eq 0 ] && ok "screenshot is a non-blank 1400x900 PNG" || bad "screenshot"
for d in Path "Edges" "Debug image"; do
  grep -E "^  $d.* Ok " "$TMP/log" > /dev/null && ok "display $d: Ok" || bad "display $d not Ok: $(grep "^  $d" "$TMP/log")"
done

sed 's/^    Fixed Frame: odom/    Fixed Frame: no_such_frame/' "$SRC/rviz/thin_wire_vo.rviz" > "$TMP/bad.rviz"
TWV_BUILD_DIR=$BUILD "$SRC/scripts/rviz_screenshot.sh" --out "$TMP/bad.png" --after 0 --config "$TMP/bad.rviz" > "$TMP/badlog" 2>&1
rc=$?
[ $rc -ne 0 ] && grep -q "displays in error" "$TMP/badlog" && ok "display errors -> exit $rc" || bad "display errors not detected (exit $rc)"

echo "$PASS passed, $FAIL failed"
[ $FAIL -eq 0 ]
