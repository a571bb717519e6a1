#!/usr/bin/env bash
# dataset_player: --to-bag conversion of generated folders (checked with the Python rosbag
# API), bad input, and live playback on a private roscore: image/camera_info/imu/clock
# with the original stamps, ~scale, ~pause/~resume, ~lockstep_status, exit at the end.
# usage: test_dataset_player.sh BUILD_DIR
set -uo pipefail
BUILD=${1:?usage: test_dataset_player.sh BUILD_DIR}
HERE="$(cd "$(dirname "$0")" && pwd)"
SRC="$(cd "$HERE/../.." && pwd)"
DP="$BUILD/devel/lib/thin_wire_vo/dataset_player"
[ -x "$DP" ] || { echo "FAIL: $DP not built"; exit 1; }
# shellcheck source=ros_test_lib.sh
source "$(dirname "$0")/ros_test_lib.sh"

/usr/bin/python3 "$SRC/test/core/dataset/make_tiny_datasets.py" "$TMP/data" || { echo "FAIL: fixtures"; exit 1; }

# 1. --to-bag
if "$DP" --to-bag "$TMP/data/euroc" "$TMP/e.bag" > "$TMP/out" 2> /dev/null; then
  ok "--to-bag euroc: $(cat "$TMP/out")"
else
  bad "--to-bag euroc failed"
fi
"$DP" --to-bag "$TMP/data/phone" "$TMP/p.bag" > /dev/null 2>&1 && ok "--to-bag phone" || bad "--to-bag phone"
/usr/bin/python3 - "$TMP" <<'EOF'
import sys, rosbag
tmp = sys.argv[1]
ns = sorted(int(l.split(",")[0]) for l in open(tmp + "/data/euroc/mav0/cam0/data.csv") if not l.startswith("#"))
ns = [t for i, t in enumerate(ns) if i not in (10, 15)]  # the missing and the corrupt frame
b = rosbag.Bag(tmp + "/e.bag")
info = b.get_type_and_topic_info().topics
assert info["/cam0/image_raw"].msg_type == "sensor_msgs/Image", info
assert info["/cam0/camera_info"].msg_type == "sensor_msgs/CameraInfo"
assert info["/imu0"].msg_type == "sensor_msgs/Imu"
assert info["/cam0/image_raw"].message_count == 22 and info["/cam0/camera_info"].message_count == 22
stamps = [m.header.stamp.to_nsec() for _, m, _ in b.read_messages(topics=["/cam0/image_raw"])]
assert all(abs(a - e) < 1000 for a, e in zip(stamps, ns)) and len(stamps) == len(ns), (stamps[:3], ns[:3])
for _, m, _ in b.read_messages(topics=["/cam0/camera_info"]):
    assert m.K[0] == 250.0 and m.width == 320 and m.distortion_model == "plumb_bob"
    break
imu_rows = sum(1 for l in open(tmp + "/data/euroc/mav0/imu0/data.csv") if not l.startswith("#"))
assert info["/imu0"].message_count == imu_rows, (info["/imu0"].message_count, imu_rows)
p = rosbag.Bag(tmp + "/p.bag")
for _, m, _ in p.read_messages(topics=["/cam0/image_raw"]):
    assert m.encoding == "bgr8", m.encoding  # colour JPEGs kept in colour without --mono
    break
EOF
[ $? -eq 0 ] && ok "--to-bag contents (topics, types, counts, original stamps)" || bad "--to-bag contents"

expect_fail() {
  local name=$1
  shift
  "$@" > /dev/null 2> "$TMP/err"
  local rc=$?
  if [ $rc -ne 0 ] && [ $rc -lt 128 ] && [ "$(grep -c . "$TMP/err")" -eq 1 ]; then
    ok "bad input: $name -> exit $rc: $(cat "$TMP/err")"
  else
    bad "bad input: $name -> exit $rc: $(head -3 "$TMP/err")"
  fi
}
expect_fail "--to-bag missing dir" "$DP" --to-bag "$TMP/nope" "$TMP/x.bag"
expect_fail "--to-bag of a bag" "$DP" --to-bag "$TMP/e.bag" "$TMP/x.bag"
expect_fail "--to-bag no output" "$DP" --to-bag "$TMP/data/euroc"
expect_fail "--to-bag unwritable" "$DP" --to-bag "$TMP/data/euroc" "$TMP/no/such/dir/x.bag"
"$DP" --help | grep -q "usage: dataset_player" && ok "--help" || bad "--help"

# 2. live playback on a private master.
start_roscore

# Listener: counts messages, checks stamps, pauses after 5 frames for 1 s and resumes.
cat > "$TMP/listen.py" <<'EOF'
import sys, time, rospy
from sensor_msgs.msg import Image, CameraInfo, Imu
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger
out, want_w, do_pause = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
rospy.init_node("listener", anonymous=True)
imgs, infos, imus, clocks = [], [], [], []
rospy.Subscriber("/image", Image, lambda m: imgs.append((m.header.stamp.to_nsec(), m.width, m.encoding, time.time())), queue_size=100)
rospy.Subscriber("/camera_info", CameraInfo, lambda m: infos.append((m.header.stamp.to_nsec(), m.width, m.K[0])), queue_size=100)
rospy.Subscriber("/imu", Imu, lambda m: imus.append(m.header.stamp.to_nsec()), queue_size=1000)
rospy.Subscriber("/clock", Clock, lambda m: clocks.append(m.clock.to_nsec()), queue_size=1000)
t_end = time.time() + 30
paused_ok = None
while time.time() < t_end and not rospy.is_shutdown():
    if do_pause and paused_ok is None and len(imgs) >= 5:
        rospy.ServiceProxy("/dataset_player/pause", Trigger)()
        time.sleep(0.3)
        n = len(imgs)
        time.sleep(1.0)
        paused_ok = len(imgs) == n
        rospy.ServiceProxy("/dataset_player/resume", Trigger)()
    if len(imgs) >= 22 and time.time() - imgs[-1][3] > 1.0:
        break
    time.sleep(0.05)
with open(out, "w") as f:
    f.write("%d %d %d %d %s\n" % (len(imgs), len(infos), len(imus), len(clocks), paused_ok))
    f.write(" ".join(str(s) for s, _, _, _ in imgs) + "\n")
    f.write("%s %s\n" % (imgs[0][1] if imgs else -1, infos[0][1:] if infos else None))
    ok_clock = all(a <= b for a, b in zip(clocks, clocks[1:]))
    f.write("clock_monotonic=%s\n" % ok_clock)
EOF

play_and_check() {  # $1 name, $2 input, $3 pause 0/1, $4 expected width, rest: player args
  local name=$1 input=$2 pause=$3 width=$4
  shift 4
  /usr/bin/python3 "$TMP/listen.py" "$TMP/res_$name" "$width" "$pause" > "$TMP/listen_$name.log" 2>&1 &
  local lpid=$!
  sleep 1.5
  timeout 60 "$DP" "$input" _wait_for_subscriber:=10 "$@" > "$TMP/player_$name.log" 2>&1
  local prc=$?
  wait $lpid
  [ $prc -eq 0 ] && ok "$name: player exited 0 at the end" || bad "$name: player exit $prc: $(tail -2 "$TMP/player_$name.log")"
  /usr/bin/python3 - "$TMP" "$TMP/res_$name" "$width" "$pause" <<'EOF'
import sys
tmp, res, width, pause = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4] == "1"
lines = open(res).read().splitlines()
n_img, n_info, n_imu, n_clock, paused_ok = lines[0].split()
ns = sorted(int(l.split(",")[0]) for l in open(tmp + "/data/euroc/mav0/cam0/data.csv") if not l.startswith("#"))
ns = [t for i, t in enumerate(ns) if i not in (10, 15)]
got = [int(x) for x in lines[1].split()]
assert int(n_img) == 22 and int(n_info) == 22, lines[0]
assert all(abs(a - e) < 1000 for a, e in zip(got, ns)), "stamps differ from the data"
imu_rows = sum(1 for l in open(tmp + "/data/euroc/mav0/imu0/data.csv") if not l.startswith("#"))
assert int(n_imu) >= imu_rows - 5, (n_imu, imu_rows)  # all but possibly the very first ones
assert int(n_clock) > 0 and lines[3] == "clock_monotonic=True", lines[3]
w = lines[2].split()[0]
assert int(w) == width, (w, width)
if pause:
    assert paused_ok == "True", "frames kept coming while paused"
EOF
  [ $? -eq 0 ] && ok "$name: stamps, counts, clock$([ "$pause" = 1 ] && echo ', pause/resume')" || bad "$name: $(head -3 "$TMP/res_$name" 2>/dev/null)"
}
play_and_check "play" "$TMP/data/euroc" 1 320
play_and_check "play_scaled" "$TMP/data/euroc" 0 160 _scale:=0.5 _rate:=4
# (_param:= values stay on the master after a run: reset scale explicitly)
play_and_check "play_bag" "$TMP/e.bag" 0 320 _rate:=4 _scale:=1.0

# Lock-step: a fake detector answers each image with a TrackingStatus 0.15 s later; at rate 0
# the player must wait for each answer (never two frames unanswered), deliver all 22 frames
# and report no timeout. Nobody answering: each frame times out and the player still ends.
cat > "$TMP/answer.py" <<'EOF2'
import sys, time, threading, rospy
from sensor_msgs.msg import Image
from thin_wire_vo.msg import TrackingStatus
out = sys.argv[1]
rospy.init_node("fake_detector", anonymous=True)
pub = rospy.Publisher("/fake/status", TrackingStatus, queue_size=10)
got, answered, worst = [], [0], [0]
lock = threading.Lock()
def on_img(m):
    with lock:
        got.append(m.header.stamp)
        worst[0] = max(worst[0], len(got) - answered[0])
rospy.Subscriber("/image", Image, on_img, queue_size=100)
t_end = time.time() + 40
while time.time() < t_end and not rospy.is_shutdown():
    with lock:
        todo = got[answered[0]:]
    for st in todo:
        time.sleep(0.15)
        s = TrackingStatus()
        s.header.stamp = st
        pub.publish(s)
        with lock:
            answered[0] += 1
    if len(got) >= 22 and answered[0] == len(got):
        break
    time.sleep(0.01)
open(out, "w").write("%d %d\n" % (len(got), worst[0]))
EOF2
ros_env  # the fake detector imports thin_wire_vo.msg from the build
/usr/bin/python3 "$TMP/answer.py" "$TMP/res_lock" > "$TMP/answer.log" 2>&1 &
apid=$!
sleep 1.5
t0=$(date +%s.%N)
timeout 60 "$DP" "$TMP/data/euroc" _wait_for_subscriber:=3 _rate:=0 _lockstep_status:=/fake/status \
  _lockstep_timeout_s:=1.0 > "$TMP/player_lock.log" 2>&1
prc=$?
t1=$(date +%s.%N)
wait $apid
read -r n worst < "$TMP/res_lock" 2>/dev/null
if [ $prc -eq 0 ] && [ "${n:-0}" -eq 22 ] && [ "${worst:-9}" -le 1 ] &&
   grep -q "0 frames without a status in time" "$TMP/player_lock.log" &&
   /usr/bin/python3 -c "import sys; sys.exit(0 if $t1 - $t0 > 22 * 0.15 else 1)"; then
  ok "lock-step: 22 frames, at most $worst unanswered, waited for each status ($(/usr/bin/python3 -c "print('%.1f' % ($t1 - $t0))") s)"
else
  bad "lock-step: exit $prc, frames ${n:-?}, unanswered ${worst:-?}: $(tail -2 "$TMP/player_lock.log") | fake detector: $(tail -2 "$TMP/answer.log")"
fi
timeout 60 "$DP" "$TMP/data/euroc" _wait_for_subscriber:=1 _rate:=0 _lockstep_status:=/nobody/status \
  _lockstep_timeout_s:=0.05 > "$TMP/player_lock2.log" 2>&1
prc=$?
[ $prc -eq 0 ] && grep -q "22 frames without a status in time" "$TMP/player_lock2.log" &&
  ok "lock-step without answers: every frame timed out, player ended" ||
  bad "lock-step without answers: exit $prc: $(tail -2 "$TMP/player_lock2.log")"
rosparam delete /dataset_player > /dev/null 2>&1 || true

# Bad live input: missing path -> one FATAL line, non-zero, no hang.
timeout 20 "$DP" "$TMP/nope" > "$TMP/bad.log" 2>&1
rc=$?
[ $rc -ne 0 ] && [ $rc -ne 124 ] && grep -q "no such file" "$TMP/bad.log" && ok "live bad input -> exit $rc" || bad "live bad input -> exit $rc $(cat "$TMP/bad.log")"

echo "$PASS passed, $FAIL failed"
[ $FAIL -eq 0 ]
