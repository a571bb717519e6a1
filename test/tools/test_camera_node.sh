#!/usr/bin/env bash
# camera_node with a video file as the source (an MJPG .avi written here with OpenCV), on a
# private roscore: image_raw + camera_info arrive with the right size, encoding, frame_id,
# rate and order, camera_info equals config/camera_example.yaml (and is scaled for another
# size), loop, exit at the end of the file, clear errors on a missing device / file /
# calibration.
# usage: test_camera_node.sh BUILD_DIR
set -uo pipefail
BUILD=${1:?usage: test_camera_node.sh BUILD_DIR}
BUILD=$(cd "$BUILD" && pwd)
HERE="$(cd "$(dirname "$0")" && pwd)"
SRC="$(cd "$HERE/../.." && pwd)"
CN="$BUILD/devel/lib/thin_wire_vo/camera_node"
[ -x "$CN" ] || { echo "FAIL: $CN not built"; exit 1; }
# shellcheck source=ros_test_lib.sh
source "$(dirname "$0")/ros_test_lib.sh"
ros_env
CALIB="$SRC/config/camera_example.yaml"

"$CN" --help | grep -q "usage: camera_node" && ok "--help" || bad "--help"

# A 640x480 MJPG video, 25 frames; frame k has grey level 40 + 6k (order check) and a
# moving bright square.
/usr/bin/python3 - "$TMP/clip.avi" <<'EOF' || { bad "could not write the test video"; echo "$PASS passed, $FAIL failed"; exit 1; }
import sys
import cv2
import numpy as np
w = cv2.VideoWriter(sys.argv[1], cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (640, 480))
assert w.isOpened(), "VideoWriter MJPG failed"
for k in range(25):
    img = np.full((480, 640, 3), 40 + 6 * k, np.uint8)
    cv2.rectangle(img, (20 + 20 * k, 200), (80 + 20 * k, 260), (255, 255, 255), -1)
    w.write(img)
w.release()
c = cv2.VideoCapture(sys.argv[1])
assert int(c.get(cv2.CAP_PROP_FRAME_COUNT)) == 25
EOF
ok "test video written ($(stat -c %s "$TMP/clip.avi") bytes)"

start_roscore

# Listener: records image and camera_info messages on /camera/* for up to $2 s (stops 1 s
# after the last image), then writes them as JSON.
cat > "$TMP/listen.py" <<'EOF'
import json, sys, time
import numpy as np
import rospy
from sensor_msgs.msg import CameraInfo, Image
out, secs = sys.argv[1], float(sys.argv[2])
rospy.init_node("cam_listener", anonymous=True)
imgs, infos = [], []
def on_img(m):
    a = np.frombuffer(m.data, np.uint8).reshape(m.height, m.step)
    imgs.append(dict(stamp=m.header.stamp.to_sec(), w=m.width, h=m.height, enc=m.encoding,
                     frame_id=m.header.frame_id, step=m.step, level=float(np.median(a[:, :40])),
                     wall=time.time()))
def on_info(m):
    infos.append(dict(stamp=m.header.stamp.to_sec(), w=m.width, h=m.height, K=list(m.K), D=list(m.D),
                      R=list(m.R), P=list(m.P), model=m.distortion_model, frame_id=m.header.frame_id))
rospy.Subscriber("/camera/image_raw", Image, on_img, queue_size=200)
rospy.Subscriber("/camera/camera_info", CameraInfo, on_info, queue_size=200)
open(out + ".ready", "w").close()
t_end = time.time() + secs
while time.time() < t_end and not rospy.is_shutdown():
    if imgs and time.time() - imgs[-1]["wall"] > 1.0:
        break
    time.sleep(0.05)
json.dump(dict(imgs=imgs, infos=infos), open(out, "w"))
EOF

start_listener() {  # $1 result file, $2 seconds
  rm -f "$1.ready"
  /usr/bin/python3 "$TMP/listen.py" "$1" "$2" > "$1.log" 2>&1 &
  LPID=$!
  for _ in $(seq 100); do [ -f "$1.ready" ] && break; sleep 0.1; done
  sleep 0.5
}

# 1. The file at 20 Hz, bgr8, to the end (no loop): node exits 0 by itself.
start_listener "$TMP/r1.json" 20
T0=$(date +%s%N)
timeout 30 "$CN" __ns:=camera __name:=cam1 _device:="$TMP/clip.avi" _fps:=20 \
  _frame_id:=cam_test _camera_info_url:="file://$CALIB" > "$TMP/cam1.log" 2>&1
rc=$?
echo "     (25 frames at 20 Hz took $(( ($(date +%s%N) - T0) / 1000000 )) ms, incl. start-up)"
wait $LPID
[ $rc -eq 0 ] && ok "end of file -> exit 0 ($(grep -o "end of .*" "$TMP/cam1.log" | sed 's/\x1b\[[0-9;]*m//g'))" || bad "exit $rc: $(tail -3 "$TMP/cam1.log")"
/usr/bin/python3 - "$TMP/r1.json" "$CALIB" <<'EOF'
import json, sys
import numpy as np
import yaml
r = json.load(open(sys.argv[1]))
y = yaml.safe_load(open(sys.argv[2]))
imgs, infos = r["imgs"], r["infos"]
fails = []
def check(c, what):
    print(("ok   " if c else "FAIL ") + what)
    if not c: fails.append(what)
# The two topics connect separately: the first message(s) of either may be missed while
# connecting, so compare the pairs from the first stamp both topics received on.
t0 = max(imgs[0]["stamp"], infos[0]["stamp"]) if imgs and infos else 0.0
pi = [i for i in imgs if i["stamp"] >= t0]
pc = [c for c in infos if c["stamp"] >= t0]
check(20 <= len(pi) <= 25 and len(pc) == len(pi) and len(imgs) - len(pi) <= 2 and len(infos) - len(pc) <= 2,
      "%d images, %d camera_infos, %d pairs from the first common stamp (25 frames; the first may be missed while connecting)" % (len(imgs), len(infos), len(pi)))
if not imgs: sys.exit(1)
check(all(i["w"] == 640 and i["h"] == 480 and i["enc"] == "bgr8" and i["step"] == 1920 for i in imgs), "640x480 bgr8, step 1920")
check(all(i["frame_id"] == "cam_test" for i in imgs + infos), "frame_id cam_test on images and camera_info")
check([i["stamp"] for i in pi] == [c["stamp"] for c in pc], "camera_info stamps = image stamps")
lv = [i["level"] for i in imgs]
check(all(b > a for a, b in zip(lv, lv[1:])) and lv[-1] > 40 + 6 * 23, "frames in file order, up to the last (grey %.0f..%.0f)" % (lv[0], lv[-1]))
dt = np.diff([i["stamp"] for i in imgs])
check(abs(np.median(dt) - 0.05) < 0.01, "rate %.1f Hz (asked 20)" % (1.0 / np.median(dt)))
c = infos[0]
check(c["w"] == y["image_width"] and c["h"] == y["image_height"], "camera_info size = calibration")
check(np.allclose(c["K"], y["camera_matrix"]["data"]), "K = calibration")
check(np.allclose(c["D"], y["distortion_coefficients"]["data"]) and c["model"] == y["distortion_model"], "D and model = calibration")
check(np.allclose(c["R"], y["rectification_matrix"]["data"]) and np.allclose(c["P"], y["projection_matrix"]["data"]), "R, P = calibration")
sys.exit(1 if fails else 0)
EOF
[ $? -eq 0 ] && ok "images and camera_info (file source, native size)" || bad "images and camera_info (native size)"

# 2. mono8, resized to 320x240, looped: calibration scaled by 0.5, more than 25 frames.
start_listener "$TMP/r2.json" 4
"$CN" __ns:=camera __name:=cam2 _device:="$TMP/clip.avi" _fps:=25 _encoding:=mono8 \
  _width:=320 _height:=240 _loop:=true _camera_info_url:="$CALIB" > "$TMP/cam2.log" 2>&1 &
NODE_PID=$!
wait $LPID
kill -0 "$NODE_PID" 2>/dev/null && ok "looping file: still running after the file's end" || bad "looping node exited: $(tail -3 "$TMP/cam2.log")"
kill -INT "$NODE_PID" 2>/dev/null
wait "$NODE_PID" 2>/dev/null
NODE_PID=""
/usr/bin/python3 - "$TMP/r2.json" <<'EOF'
import json, sys
import numpy as np
r = json.load(open(sys.argv[1]))
imgs, infos = r["imgs"], r["infos"]
assert len(imgs) >= 40, len(imgs)
assert all(i["w"] == 320 and i["h"] == 240 and i["enc"] == "mono8" and i["step"] == 320 for i in imgs)
assert all(i["frame_id"] == "camera_optical" for i in imgs)  # default
lv = [i["level"] for i in imgs]
assert sum(1 for a, b in zip(lv, lv[1:]) if b < a) >= 1, "no wrap-around seen"
c = infos[-1]
assert c["w"] == 320 and c["h"] == 240, (c["w"], c["h"])
assert np.allclose(c["K"], [260, 0, 159.75, 0, 260, 119.75, 0, 0, 1]), c["K"]
assert np.allclose(c["P"][:4], [260, 0, 159.75, 0]), c["P"]
print("     %d mono8 320x240 frames; K scaled to fx=%.1f cx=%.2f" % (len(imgs), c["K"][0], c["K"][2]))
EOF
[ $? -eq 0 ] && ok "mono8 320x240 looped, camera_info scaled" || bad "mono8/resize/loop"
grep -q "scaling K and P" "$TMP/cam2.log" && ok "scaling of the calibration is reported" || bad "no scaling warning"

# 3. Clear errors: one FATAL line naming the cause, exit 1, no hang.
NBAD=0
expect_error() {  # $1 what, $2 expected text, rest: params
  local what=$1 want=$2
  shift 2
  NBAD=$((NBAD + 1))  # own node name each time: _params stay on the master
  timeout 20 "$CN" __name:=cam_bad$NBAD "$@" > "$TMP/bad.log" 2>&1
  local rc=$?
  if [ $rc -eq 1 ] && grep -q "$want" "$TMP/bad.log"; then
    ok "$what -> exit 1: $(grep FATAL "$TMP/bad.log" | sed 's/\x1b\[[0-9;]*m//g; s/.*\]: //')"
  else
    bad "$what -> exit $rc: $(tail -2 "$TMP/bad.log")"
  fi
}
expect_error "missing V4L2 device" "no camera /dev/video17" _device:=17
expect_error "missing file" "no such file or device" _device:=/no/such/clip.avi
expect_error "not a video" "cannot decode video file" _device:="$CALIB"
expect_error "missing calibration" "cannot load the calibration" _device:="$TMP/clip.avi" _camera_info_url:=file:///no/such.yaml
expect_error "bad encoding" "~encoding must be" _device:="$TMP/clip.avi" _encoding:=yuv422

# 4. launch/live.launch (camera_node + detector nodelet) on the clip, when the detector is
#    built in this build dir: the detector publishes an alert array for every frame.
if [ -f "$BUILD/devel/lib/libthin_wire_vo_nodelet.so" ]; then
  roslaunch thin_wire_vo live.launch device:="$TMP/clip.avi" loop:=true fps:=10 use_imu:=false \
    output:=log > "$TMP/live.log" 2>&1 &
  LIVE_PID=$!
  /usr/bin/python3 - <<'EOF'
import sys, time, rospy
from thin_wire_vo.msg import WireAlertArray
rospy.init_node("live_check", anonymous=True)
got = []
rospy.Subscriber("/thin_wire_vo/alerts", WireAlertArray, lambda m: got.append(m.header.stamp.to_sec()))
t_end = time.time() + 40
while time.time() < t_end and len(got) < 20:
    time.sleep(0.1)
print("     live.launch: %d alert arrays received" % len(got))
sys.exit(0 if len(got) >= 20 else 1)
EOF
  rc=$?
  kill -INT "$LIVE_PID" 2>/dev/null
  wait "$LIVE_PID" 2>/dev/null
  if [ $rc -eq 0 ]; then
    ok "live.launch: camera_node -> detector -> /thin_wire_vo/alerts"
  else
    bad "live.launch: no alerts: $(grep -E "ERROR|FATAL" "$TMP/live.log" | head -3)"
  fi
else
  echo "skip live.launch check: the detector nodelet is not built in $BUILD"
fi

echo "$PASS passed, $FAIL failed"
[ $FAIL -eq 0 ]
