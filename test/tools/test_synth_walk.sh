#!/usr/bin/env bash
# CLI test of synth_walk: output formats, byte-identical re-runs, seed sensitivity,
# scene.yaml round trip, and one-line errors with non-zero exit on bad input.
# Usage: test_synth_walk.sh BUILD_DIR
set -u
BUILD=${1:?usage: $0 BUILD_DIR}
BIN=$(find "$BUILD" -type f -name synth_walk -perm -u+x | head -1)
[ -x "$BIN" ] || { echo "FAIL: synth_walk not found under $BUILD"; exit 1; }
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
ok() { echo "ok: $*"; }
SMALL="--frames 12 --width 188 --height 120 --quiet"

# --- formats -------------------------------------------------------------------------
"$BIN" --scene demo --seed 3 --out "$T/a" $SMALL 2> "$T/a.log" || fail "demo render failed: $(cat "$T/a.log")"
for f in walk.bag groundtruth.tum wires.yaml scene.yaml contact_sheet.png mav0/cam0/data.csv \
         mav0/cam0/sensor.yaml mav0/imu0/data.csv mav0/imu0/sensor.yaml; do
  [ -s "$T/a/$f" ] || fail "missing $f"
done
[ "$(ls "$T/a/mav0/cam0/data" | wc -l)" = 12 ] || fail "expected 12 EuRoC frames"
[ "$(ls "$T/a/wire_masks" | wc -l)" = 12 ] || fail "expected 12 masks"
[ "$(head -1 "$T/a/mav0/cam0/data.csv")" = "#timestamp [ns],filename" ] || fail "cam0 data.csv header"
head -1 "$T/a/mav0/imu0/data.csv" | grep -q '^#timestamp \[ns\],w_RS_S_x \[rad s^-1\]' || fail "imu0 data.csv header"
sed -n 2p "$T/a/mav0/cam0/data.csv" | grep -q '^1000000000,1000000000.png$' || fail "first frame must be at 1.0 s"
grep -q '^%YAML:1.0' "$T/a/mav0/cam0/sensor.yaml" || fail "sensor.yaml directive"
grep -q 'intrinsics: \[' "$T/a/mav0/cam0/sensor.yaml" || fail "sensor.yaml intrinsics"
[ "$(grep -vc '^#' "$T/a/groundtruth.tum")" = 12 ] || fail "groundtruth.tum rows"
[ "$(sed -n 2p "$T/a/groundtruth.tum" | wc -w)" = 8 ] || fail "groundtruth.tum columns"
grep -q '^wires:' "$T/a/wires.yaml" && grep -q 'level: head' "$T/a/wires.yaml" && grep -q 'hazard: true' "$T/a/wires.yaml" \
  || fail "wires.yaml content"
# IMU: 200 Hz from 1.0 s to the last frame (11/30 s later) -> 74 samples.
[ "$(grep -vc '^#' "$T/a/mav0/imu0/data.csv")" = 74 ] || fail "imu rows: $(grep -vc '^#' "$T/a/mav0/imu0/data.csv")"
grep -q 'synth_walk: scene demo' "$T/a.log" || fail "no summary on stderr"
if /usr/bin/python3 -c "import rosbag" 2> /dev/null; then
  /usr/bin/python3 - "$T/a/walk.bag" << 'PY' || fail "bag content"
import sys, rosbag
b = rosbag.Bag(sys.argv[1])
info = b.get_type_and_topic_info().topics
assert info['/cam0/image_raw'].msg_type == 'sensor_msgs/Image' and info['/cam0/image_raw'].message_count == 12
assert info['/cam0/camera_info'].msg_type == 'sensor_msgs/CameraInfo'
assert info['/imu0'].msg_type == 'sensor_msgs/Imu' and info['/imu0'].message_count == 74
for _, m, t in b.read_messages(topics=['/cam0/image_raw']):
    assert m.encoding == 'mono8' and m.header.frame_id == 'cam0' and m.width == 188 and m.height == 120
    assert t == m.header.stamp
for _, m, _ in b.read_messages(topics=['/cam0/camera_info']):
    assert m.distortion_model == 'plumb_bob' and m.header.frame_id == 'cam0'
s = [0.0, 0.0, 0.0]
n = 0
for _, m, _ in b.read_messages(topics=['/imu0']):
    assert m.header.frame_id == 'cam0'
    a = m.linear_acceleration
    s = [s[0] + a.x, s[1] + a.y, s[2] + a.z]
    n += 1
g = sum((c / n) ** 2 for c in s) ** 0.5
assert 9.5 < g < 10.1, g   # standing still: mean specific force = gravity (+ bias, noise / sqrt(74))
PY
else
  echo "skip: python3 rosbag not available, bag content not checked"
fi
ok "formats"

# --- --bag / --euroc select the outputs ---------------------------------------------
"$BIN" --scene demo --seed 3 --out "$T/bagonly" $SMALL --bag 2> /dev/null || fail "--bag render"
[ -f "$T/bagonly/walk.bag" ] && [ ! -d "$T/bagonly/mav0" ] || fail "--bag must write only the bag"
"$BIN" --scene demo --seed 3 --out "$T/euroconly" $SMALL --euroc 2> /dev/null || fail "--euroc render"
[ ! -f "$T/euroconly/walk.bag" ] && [ -d "$T/euroconly/mav0" ] || fail "--euroc must write only mav0"
ok "output selection"

# --- determinism ----------------------------------------------------------------------
"$BIN" --scene demo --seed 3 --out "$T/b" $SMALL 2> /dev/null || fail "second render"
diff -r "$T/a" "$T/b" > /dev/null && ok "same seed -> byte-identical output" || fail "same seed gave different files: $(diff -rq "$T/a" "$T/b" | head -3)"
"$BIN" --scene demo --seed 3 --out "$T/t2" $SMALL --threads 2 2> /dev/null || fail "threaded render"
diff -r "$T/a" "$T/t2" > /dev/null && ok "2 threads -> byte-identical output" || fail "thread count changed the output"
"$BIN" --scene demo --seed 4 --out "$T/c" $SMALL 2> /dev/null || fail "seed 4 render"
cmp -s "$T/a/wires.yaml" "$T/c/wires.yaml" && fail "different seed, same wires.yaml"
cmp -s "$T/a/mav0/cam0/data/1000000000.png" "$T/c/mav0/cam0/data/1000000000.png" && fail "different seed, same image"
ok "different seed -> different output"
# scene.yaml reproduces the walk.
"$BIN" --scene "$T/a/scene.yaml" --out "$T/d" --quiet 2> /dev/null || fail "render from scene.yaml"
diff -r -x scene.yaml "$T/a" "$T/d" > /dev/null && ok "scene.yaml round trip" || fail "scene.yaml did not reproduce: $(diff -rq -x scene.yaml "$T/a" "$T/d" | head -3)"

# The example scene file renders, with its two wires.
SRC=$(cd "$(dirname "$0")/../.." && pwd)
"$BIN" --scene "$SRC/config/scenes/custom_example.yaml" --seed 7 --out "$T/x" $SMALL 2> /dev/null || fail "example scene file"
[ "$(grep -c 'level: head' "$T/x/wires.yaml")" = 1 ] && [ "$(grep -c 'level: side' "$T/x/wires.yaml")" = 1 ] \
  && ok "example scene file" || fail "example scene file wires"

# --- bad input: one line on stderr, non-zero exit -------------------------------------
expect_error() {
  local what=$1; shift
  "$@" > "$T/out.txt" 2> "$T/err.txt"
  local rc=$?
  if [ $rc -eq 0 ]; then fail "$what: exit 0"; return; fi
  [ "$(wc -l < "$T/err.txt")" = 1 ] || fail "$what: expected one line, got: $(cat "$T/err.txt")"
  grep -q 'error' "$T/err.txt" || fail "$what: no error message"
  ok "$what -> $(cat "$T/err.txt")"
}
expect_error "unknown scene" "$BIN" --scene no_such_scene --seed 1 --out "$T/e"
expect_error "missing yaml" "$BIN" --scene "$T/none.yaml" --out "$T/e"
printf 'camera: {width: 100\n  bad: [' > "$T/broken.yaml"
expect_error "unparsable yaml" "$BIN" --scene "$T/broken.yaml" --out "$T/e"
printf 'base: demo\ncamera:\n  fps: 1000\n' > "$T/fps.yaml"
expect_error "out-of-range fps" "$BIN" --scene "$T/fps.yaml" --out "$T/e"
printf 'base: demo\ncamera:\n  colour: 3\n' > "$T/unknown.yaml"
expect_error "unknown parameter" "$BIN" --scene "$T/unknown.yaml" --out "$T/e"
printf 'base: demo\nwires:\n  - level: head\n    height_m: 2.2\n' > "$T/wire.yaml"
expect_error "wire height outside its level" "$BIN" --scene "$T/wire.yaml" --out "$T/e"
expect_error "width too small" "$BIN" --scene demo --out "$T/e" --width 8 --height 8
expect_error "bad seed" "$BIN" --scene demo --seed -3 --out "$T/e"
expect_error "missing --out" "$BIN" --scene demo
expect_error "unknown option" "$BIN" --scene demo --out "$T/e" --colour
touch "$T/file"
expect_error "unwritable out" "$BIN" --scene demo --out "$T/file/sub" --frames 1
"$BIN" --help | grep -q 'street_head_wire' || fail "--help lists the scenes"

if [ $fails -gt 0 ]; then echo "$fails failure(s)"; exit 1; fi
echo "all synth_walk CLI checks passed"
