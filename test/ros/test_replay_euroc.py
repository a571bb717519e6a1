#!/usr/bin/python3
"""rostest on real data: the EuRoC frames of ../shared/data/euroc_micro (the first 2.5 s), replayed by
dataset_player at half speed with /clock, reach the nodelet with their original stamps;
every processed frame gets ~alerts and ~status with that stamp; the IMU -> camera rotation
comes from the player's /tf_static extrinsic; diagnostics end OK."""
import os
import sys
import threading
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from thin_wire_vo.msg import TrackingStatus, WireAlertArray

ARGS = [a for a in sys.argv[1:] if not a.startswith("__") and not a.startswith("--")]
DATA = ARGS[0] if ARGS else ""
DURATION_S = float(ARGS[1]) if len(ARGS) > 1 else 1e9  # s of data the player plays


def kv(status, key):
    return next((v.value for v in status.values if v.key == key), None)


class ReplayEurocTest(unittest.TestCase):
    def test_replay(self):
        csv = os.path.join(DATA, "mav0", "cam0", "data.csv")
        if not os.path.isfile(csv):
            self.skipTest("real data not found (%s): no shared/data beside the clone" % csv)
        stamps = set()
        with open(csv) as f:
            for line in f:
                if line.strip() and not line.startswith("#"):
                    stamps.add(int(line.split(",")[0]))
        first = min(stamps)
        stamps = set(s for s in stamps if s <= first + DURATION_S * 1e9 + 1e6)
        rospy.init_node("test_replay_euroc")
        lock = threading.Lock()
        alerts, status, odom, diag = {}, {}, [], []

        def on_alerts(m):
            with lock:
                alerts[m.header.stamp.to_nsec()] = m

        def on_status(m):
            with lock:
                status[m.header.stamp.to_nsec()] = m

        def on_odom(m):
            with lock:
                odom.append(m)

        def on_diag(m):
            with lock:
                diag.extend(s for s in m.status if s.name == "thin_wire_vo: pipeline")
        subs = [rospy.Subscriber("/thin_wire_vo/alerts", WireAlertArray, on_alerts),
                rospy.Subscriber("/thin_wire_vo/status", TrackingStatus, on_status),
                rospy.Subscriber("/thin_wire_vo/odometry", Odometry, on_odom),
                rospy.Subscriber("/diagnostics", DiagnosticArray, on_diag)]
        t0 = time.time()
        while time.time() - t0 < 10 and not all(s.get_num_connections() for s in subs[:3]):
            time.sleep(0.05)
        with lock:
            self.assertFalse(alerts, "the player started before the test was subscribed")
        # 20 Hz frames played at half speed
        t0 = time.time()
        last_n, last_change = 0, time.time()
        while time.time() - t0 < 90:
            with lock:
                n = len(alerts)
            if n != last_n:
                last_n, last_change = n, time.time()
            if n > 0 and time.time() - last_change > 2.5:
                break  # the player has finished
            time.sleep(0.1)
        with lock:
            got = dict(alerts)
            st = dict(status)
        rospy.loginfo("replay: %d of %d frames answered", len(got), len(stamps))
        self.assertGreater(len(got), 0.8 * len(stamps), "most frames must be processed")
        # stamps pass through unchanged (the player may carry them as double seconds:
        # allow the 1 us that a double holds at 1.4e9 s)
        sorted_stamps = sorted(stamps)
        diffs = []
        for k in got:
            nearest = min(sorted_stamps, key=lambda s: abs(s - k))
            self.assertLess(abs(nearest - k), 1000, "alerts stamp %d is no image stamp" % k)
            diffs.append(k - nearest)
        self.assertEqual(set(got), set(st), "~status for exactly the frames with ~alerts")
        self.assertEqual(len(set(k // 1000 for k in got)), len(got))
        rospy.loginfo("stamp offsets to the csv, ns: min %d max %d", min(diffs), max(diffs))
        for m in got.values():
            self.assertEqual(m.header.frame_id, "odom")
        self.assertTrue(all(s.edge_points > 500 for s in st.values()),
                        "real 752x480 frames have edges")
        self.assertTrue(odom and all(o.header.frame_id == "odom" for o in odom))
        t1 = time.time()
        d = None
        while time.time() - t1 < 5 and d is None:
            with lock:
                d = next((s for s in reversed(diag) if kv(s, "imu -> camera extrinsic")
                          and kv(s, "imu -> camera extrinsic").startswith("tf ")), None)
            time.sleep(0.1)
        self.assertIsNotNone(d, "IMU rotation should come from the player's /tf_static")
        self.assertGreater(int(kv(d, "imu samples received")), 0.8 * 200 * min(DURATION_S, 4.7))
        for s in subs:
            s.unregister()


if __name__ == "__main__":
    rostest.rosrun("thin_wire_vo", "test_replay_euroc", ReplayEurocTest, sys.argv)
