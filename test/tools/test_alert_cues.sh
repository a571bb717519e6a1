#!/usr/bin/env bash
# alert_cues: on a private roscore, a scripted alert sequence (silence, torso alert to the
# right with time_to_contact falling 6 -> 1 s, silence, head alert to the left, silence) is
# published; the WAV written with ~wav_out is analysed with numpy: tone only while an alert
# is active, beep interval following time_to_contact, left/right balance following bearing,
# head higher than torso. Also: a SIGKILLed node leaves a valid WAV, no audio device -> one
# warning and the node keeps running, --help / bad option.
# usage: test_alert_cues.sh BUILD_DIR
set -uo pipefail
BUILD=${1:?usage: test_alert_cues.sh BUILD_DIR}
BUILD=$(cd "$BUILD" && pwd)
AC="$BUILD/devel/lib/thin_wire_vo/alert_cues"
[ -x "$AC" ] || { echo "FAIL: $AC not built"; exit 1; }
SRC="$(cd "$(dirname "$0")/../.." && pwd)"
# shellcheck source=ros_test_lib.sh
source "$(dirname "$0")/ros_test_lib.sh"
ros_env

"$AC" --help | grep -q "usage: alert_cues" && ok "--help" || bad "--help"
"$AC" --bogus > /dev/null 2> "$TMP/err"
rc=$?
[ $rc -ne 0 ] && [ "$(grep -c . "$TMP/err")" -eq 1 ] && ok "bad option -> exit $rc" || bad "bad option -> exit $rc"

start_roscore

# Publisher of a scripted sequence, 20 Hz in message time, sent at 2x real time.
cat > "$TMP/pub.py" <<'EOF'
import math, sys, time, rospy
from thin_wire_vo.msg import WireAlert, WireAlertArray
from alert_publisher import connected_publisher
mode = sys.argv[1]
pub = connected_publisher(queue_size=500)
T0 = 1000.0
def alert(level, bearing, ttc, dist):
    a = WireAlert(); a.id = 7; a.level = level; a.bearing = bearing
    a.time_to_contact = ttc; a.distance = dist; a.height = 1.7 if level == 2 else 1.2
    a.confidence = 0.9
    return a
n = 300 if mode == "full" else 60
for k in range(n):
    t = 0.05 * k
    m = WireAlertArray()
    m.header.stamp = rospy.Time.from_sec(T0 + t)
    m.header.frame_id = "odom"
    if mode == "full":
        if 2.0 <= t < 8.0:
            ttc = 6.0 - (t - 2.0) * 5.0 / 6.0
            m.alerts.append(alert(WireAlert.LEVEL_TORSO, -0.4, ttc, 1.3 * ttc))
            if t >= 5.0:  # a far, not approaching wire must not take over the cue
                m.alerts.append(alert(WireAlert.LEVEL_HEAD, 0.3, float("inf"), 9.0))
        elif 10.0 <= t < 13.0:
            m.alerts.append(alert(WireAlert.LEVEL_HEAD, 0.5, 3.0, 4.0))
    else:
        m.alerts.append(alert(WireAlert.LEVEL_TORSO, 0.0, 2.0, 2.6))
    pub.publish(m)
    time.sleep(0.025)
time.sleep(0.5)
EOF

# 1. The scripted sequence -> WAV.
"$AC" __name:=cues_wav alerts:=/thin_wire_vo/alerts _wav_out:="$TMP/cues.wav" > "$TMP/node.log" 2>&1 &
NODE_PID=$!
T0=$(date +%s%N)
PYTHONPATH="$SRC/test/tools:${PYTHONPATH:-}" /usr/bin/python3 "$TMP/pub.py" full > "$TMP/pub.log" 2>&1 || bad "publisher: $(tail -3 "$TMP/pub.log")"
kill -INT "$NODE_PID"
wait "$NODE_PID"
rc=$?
NODE_PID=""
echo "     (scripted 15 s sequence took $(( ($(date +%s%N) - T0) / 1000000 )) ms)"
[ $rc -eq 0 ] && ok "node exits 0 on SIGINT" || bad "node exit $rc: $(tail -3 "$TMP/node.log")"
grep -q "finalised" "$TMP/node.log" && ok "WAV finalised on shutdown" || bad "no 'finalised' in the log"

/usr/bin/python3 - "$TMP/cues.wav" <<'EOF'
import sys, wave
import numpy as np
w = wave.open(sys.argv[1])
rate, nch, width, n = w.getframerate(), w.getnchannels(), w.getsampwidth(), w.getnframes()
x = np.frombuffer(w.readframes(n), "<i2").astype(float).reshape(-1, 2) / 32768.0
fails = []
def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        fails.append(what)
check(nch == 2 and width == 2, "16-bit stereo (%d ch, %d bytes)" % (nch, width))
dur = n / rate
check(abs(dur - 14.95) < 0.02, "duration %.3f s = span of the message stamps (14.95 s)" % dur)
def seg(t0, t1):
    return x[int(t0 * rate):int(t1 * rate)]
def peak(t0, t1):
    return np.abs(seg(t0, t1)).max()
# silence while the alerts array is empty (a beep in progress may finish: 0.12 s)
for t0, t1 in [(0.0, 2.0), (8.13, 10.0), (13.13, 14.95)]:
    check(peak(t0, t1) < 1e-4, "silence in [%.2f, %.2f] s (peak %.5f)" % (t0, t1, peak(t0, t1)))
# tone present throughout each alert: every 1.05 s window has a beep
for name, a, b in [("torso", 2.0, 8.0), ("head", 10.0, 13.0)]:
    starts = np.arange(a, b - 1.05 + 1e-9, 0.25)
    gaps = [s for s in starts if peak(s, s + 1.05) < 0.1]
    check(not gaps, "%s alert: a beep in every 1.05 s window of [%g, %g] s %s" % (name, a, b, gaps[:3]))
# beep onsets from a 2 ms envelope
win = int(0.002 * rate)
env = np.abs(x).max(axis=1)[: len(x) // win * win].reshape(-1, win).max(axis=1)
on = env > 0.05
onsets = np.nonzero(on[1:] & ~on[:-1])[0] * win / rate + win / rate
t_onsets = onsets[(onsets >= 1.99) & (onsets < 8.0)]
h_onsets = onsets[(onsets >= 9.99) & (onsets < 13.0)]
check(len(t_onsets) >= 8, "torso: %d beeps" % len(t_onsets))
check(abs(t_onsets[0] - 2.0) < 0.01 if len(t_onsets) else False, "first beep starts with the alert")
iv = np.diff(t_onsets)
# expected interval: 0.10 + 0.15 * ttc at the onset that ends it (ttc of that message)
def ttc_at(t):
    k = np.floor(t / 0.05 + 1e-6) * 0.05
    return 6.0 - (k - 2.0) * 5.0 / 6.0
exp = np.clip(0.10 + 0.15 * ttc_at(t_onsets[1:]), 0.12, 1.2)
err = np.abs(iv - exp) / exp
print("     torso beep intervals (s):", " ".join("%.3f" % v for v in iv))
print("     expected from ttc     (s):", " ".join("%.3f" % v for v in exp))
check(err.max() < 0.12, "torso: every interval within 12%% of 0.10 + 0.15*ttc (worst %.1f%%)" % (100 * err.max()))
early = np.sum((t_onsets >= 2.0) & (t_onsets < 4.0)) / 2.0
late = np.sum((t_onsets >= 6.0) & (t_onsets < 8.0)) / 2.0
check(late > 1.8 * early, "repetition rate rises as ttc falls: %.1f beeps/s (ttc 6-4.3 s) -> %.1f beeps/s (ttc 2.7-1 s)" % (early, late))
hi = np.diff(h_onsets)
check(len(hi) >= 4 and np.abs(hi - 0.55).max() < 0.03, "head (ttc 3 s): intervals %.3f..%.3f s (expected 0.55)" % (hi.min() if len(hi) else 0, hi.max() if len(hi) else 0))
# stereo balance: torso bearing -0.4 rad (right), head +0.5 rad (left)
def energy(t0, t1):
    s = seg(t0, t1)
    return (s[:, 0] ** 2).sum(), (s[:, 1] ** 2).sum()
l, r = energy(2.0, 8.0)
check(r > 3 * l, "torso to the right (bearing -0.4): R/L energy %.1f" % (r / max(l, 1e-12)))
l, r = energy(10.0, 13.0)
check(l > 3 * r, "head to the left (bearing +0.5): L/R energy %.1f" % (l / max(r, 1e-12)))
# pitch: dominant frequency of the beeps
def pitch(t0, t1):
    s = seg(t0, t1).sum(axis=1)
    s = s[np.abs(s) > 1e-3]
    f = np.abs(np.fft.rfft(s * np.hanning(len(s))))
    return np.fft.rfftfreq(len(s), 1.0 / rate)[np.argmax(f)]
pt, ph = pitch(2.0, 8.0), pitch(10.0, 13.0)
check(abs(pt - 660) < 15 and abs(ph - 1320) < 15 and ph > 1.5 * pt,
      "pitch: torso %.0f Hz, head %.0f Hz (head higher)" % (pt, ph))
sys.exit(1 if fails else 0)
EOF
[ $? -eq 0 ] && ok "WAV analysis" || bad "WAV analysis"
grep -q "torso wire, right" "$TMP/node.log" && grep -q "HEAD wire, left" "$TMP/node.log" \
  && ok "cue changes logged" || bad "cue changes not logged: $(grep alert_cues "$TMP/node.log" | head -3)"

# 2. SIGKILL: the periodically rewritten header keeps the file valid.
"$AC" __name:=cues_killed alerts:=/thin_wire_vo/alerts _wav_out:="$TMP/killed.wav" _wav_flush_s:=0.5 > "$TMP/node2.log" 2>&1 &
NODE_PID=$!
PYTHONPATH="$SRC/test/tools:${PYTHONPATH:-}" /usr/bin/python3 "$TMP/pub.py" short > "$TMP/pub2.log" 2>&1
kill -KILL "$NODE_PID"
wait "$NODE_PID" 2>/dev/null
NODE_PID=""
/usr/bin/python3 - "$TMP/killed.wav" <<'EOF'
import sys, wave
w = wave.open(sys.argv[1])
n = w.getnframes() / w.getframerate()
assert 2.4 <= n <= 2.96, n
assert len(w.readframes(w.getnframes())) == w.getnframes() * 4
print("     killed after 2.95 s of message time: header says %.2f s" % n)
EOF
[ $? -eq 0 ] && ok "SIGKILLed node leaves a valid WAV" || bad "WAV after SIGKILL invalid"

# 3. Audio device (own node name: ~ params set above stay on the master): plays, or (no device here) warns once and keeps running.
"$AC" __name:=cues_device alerts:=/thin_wire_vo/alerts > "$TMP/node3.log" 2>&1 &
NODE_PID=$!
PYTHONPATH="$SRC/test/tools:${PYTHONPATH:-}" /usr/bin/python3 "$TMP/pub.py" short > "$TMP/pub3.log" 2>&1
if kill -0 "$NODE_PID" 2>/dev/null; then
  if grep -q "playing cues on ALSA device" "$TMP/node3.log"; then
    ok "audio device: playing"
  elif [ "$(grep -c "no audio output" "$TMP/node3.log")" -eq 1 ]; then
    ok "no audio device: one warning, still running ($(grep -o "no audio output ([^)]*)" "$TMP/node3.log"))"
  else
    bad "audio device: neither playing nor one warning: $(head -3 "$TMP/node3.log")"
  fi
else
  bad "node died without an audio device: $(tail -3 "$TMP/node3.log")"
fi
kill -INT "$NODE_PID" 2>/dev/null
wait "$NODE_PID" 2>/dev/null
NODE_PID=""

echo "$PASS passed, $FAIL failed"
[ $FAIL -eq 0 ]
