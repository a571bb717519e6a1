#!/usr/bin/env bash
# scripts/print_alerts.py (the integrators' example subscriber, used by the demo): on a
# private roscore, a scripted alert sequence gives the spoken-style sentences: a new wire at
# once ("WIRE ahead - torso height - 5.2 m - 4.0 s, to the right"), again after each ~1 m of
# approach, "wire N clear" when it disappears, and "detector STALLED" when alerts stop.
# usage: test_print_alerts.sh BUILD_DIR
set -uo pipefail
BUILD=${1:?usage: test_print_alerts.sh BUILD_DIR}
BUILD=$(cd "$BUILD" && pwd)
SRC="$(cd "$(dirname "$0")/../.." && pwd)"
# shellcheck source=ros_test_lib.sh
source "$(dirname "$0")/ros_test_lib.sh"
ros_env
start_roscore

cat > "$TMP/pub.py" <<'PY'
import time, rospy
from thin_wire_vo.msg import WireAlert, WireAlertArray
from alert_publisher import connected_publisher
pub = connected_publisher(queue_size=100)
for k in range(60):  # 3 s at 20 Hz: torso wire on the right approaching from 5.2 m at 1.3 m/s
    m = WireAlertArray()
    m.header.stamp = rospy.Time.from_sec(100.0 + 0.05 * k)
    if k < 40:
        a = WireAlert(); a.id = 4; a.level = WireAlert.LEVEL_TORSO; a.bearing = -0.3
        a.distance = 5.2 - 1.3 * 0.05 * k; a.time_to_contact = a.distance / 1.3
        a.height = 1.2; a.confidence = 0.8
        m.alerts.append(a)
    pub.publish(m)
    time.sleep(0.05)
time.sleep(1.8)  # then silence: the printer must report the stall
PY
/usr/bin/python3 "$SRC/scripts/print_alerts.py" /thin_wire_vo/alerts > "$TMP/out.txt" 2>&1 &
NODE_PID=$!
sleep 1.5
PYTHONPATH="$SRC/test/tools:${PYTHONPATH:-}" /usr/bin/python3 "$TMP/pub.py" > "$TMP/pub.log" 2>&1 || bad "publisher: $(tail -3 "$TMP/pub.log")"
kill -INT "$NODE_PID" 2>/dev/null; wait "$NODE_PID" 2>/dev/null; NODE_PID=""
cat "$TMP/out.txt"
FIRST=$(grep -m1 "WIRE ahead" "$TMP/out.txt" || true)
echo "$FIRST" | grep -q "WIRE ahead - torso height - 5.2 m - 4.0 s, to the right" \
  && ok "first sentence: $FIRST" || bad "first sentence '$FIRST'"
N=$(grep -c "WIRE ahead" "$TMP/out.txt")
# 5.2 m -> 2.73 m: spoken at 5.2, then after each >= 1 m: 4.2, 3.2 (3 sentences)
[ "$N" -eq 3 ] && ok "repeated every ~1 m of approach ($N sentences)" || bad "$N sentences, expected 3"
grep -q "wire 4 clear" "$TMP/out.txt" && ok "clear when the alert ends" || bad "no 'wire 4 clear'"
grep -q "detector STALLED" "$TMP/out.txt" && ok "stall reported" || bad "no stall report"
echo "$PASS passed, $FAIL failed"
[ "$FAIL" -eq 0 ]
