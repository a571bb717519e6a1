#!/usr/bin/python3
"""rostest: a rendered walk replayed through the detector. With expect=head (a walk with a
head-level hazard wire, see the walk's wires.yaml) a head-level alert must appear and its
distance must decrease towards contact; with expect=none (no wires) no alert may appear.
Every processed frame (every ~status) must come with an ~alerts message of the same stamp."""
import os
import sys
import threading
import time
import unittest

import rospy
import rostest
from thin_wire_vo.msg import TrackingStatus, WireAlertArray

ARGS = [a for a in sys.argv[1:] if not a.startswith("__") and not a.startswith("--")]
WALK = ARGS[0] if ARGS else ""
EXPECT = ARGS[1] if len(ARGS) > 1 else "none"


def frame_count(walk):
    n = 0
    with open(os.path.join(walk, "groundtruth.tum")) as f:
        for line in f:
            if line.strip() and not line.startswith("#"):
                n += 1
    return n


class WireAlertsTest(unittest.TestCase):
    def test_alerts(self):
        rospy.init_node("test_wire_alerts")
        lock = threading.Lock()
        alerts, status = {}, {}

        def on_alerts(m):
            with lock:
                alerts[m.header.stamp.to_nsec()] = m

        def on_status(m):
            with lock:
                status[m.header.stamp.to_nsec()] = m
        subs = [rospy.Subscriber("/thin_wire_vo/alerts", WireAlertArray, on_alerts),
                rospy.Subscriber("/thin_wire_vo/status", TrackingStatus, on_status)]
        frames = frame_count(WALK)
        # Wait (wall time) until the player has played everything: no new message for 4 s.
        deadline = time.time() + 160
        last_n, last_change = -1, time.time()
        while time.time() < deadline:
            with lock:
                n = len(status)
            if n != last_n:
                last_n, last_change = n, time.time()
            elif n > 0 and time.time() - last_change > 4.0:
                break
            time.sleep(0.2)
        for s in subs:
            s.unregister()
        with lock:
            alerts, status = dict(alerts), dict(status)
        # Most frames reach the detector (a starved CPU drops some, by design: queue size 1).
        self.assertGreater(len(status), 0.6 * frames, "frames processed %d of %d" % (len(status), frames))
        missing = [t for t in status if t not in alerts]
        self.assertEqual(missing, [], "frames without an alerts message")
        rows = []  # (t, id, level, distance, ttc)
        for t in sorted(alerts):
            for a in alerts[t].alerts:
                rows.append((t * 1e-9, a.id, a.level, a.distance, a.time_to_contact))
        print("alert rows: %d in %d messages" % (len(rows), len(alerts)))
        if EXPECT == "none":
            self.assertEqual(rows, [], "alerts on a walk without wires: %s" % rows[:5])
            return
        head = [r for r in rows if r[2] == 2]
        self.assertGreater(len(head), 0, "no head-level alert (levels seen: %s)" % sorted(set(r[2] for r in rows)))
        # The longest-alerted head wire: its distance decreases towards contact.
        by_id = {}
        for r in head:
            by_id.setdefault(r[1], []).append(r)
        track = max(by_id.values(), key=len)
        print("head alert id %d: %d rows, distance %.2f -> %.2f m, ttc %.2f -> %.2f s" %
              (track[0][1], len(track), track[0][3], track[-1][3], track[0][4], track[-1][4]))
        self.assertGreaterEqual(len(track), 5)
        self.assertLess(track[-1][3], track[0][3] - 0.5, "distance does not decrease")
        # Mostly monotonic: a few frames of noise allowed, no systematic increase.
        ups = sum(1 for a, b in zip(track, track[1:]) if b[3] > a[3] + 0.15)
        self.assertLessEqual(ups, len(track) // 5, "distance goes up in %d of %d steps" % (ups, len(track)))


if __name__ == "__main__":
    rostest.rosrun("thin_wire_vo", "test_wire_alerts", WireAlertsTest)
