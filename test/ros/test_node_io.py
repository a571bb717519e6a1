#!/usr/bin/python3
"""rostest: the detector's outputs for every frame, frames and tf, stamps, reset service,
IMU diagnostics. Frames are sent lock-step (next frame once the outputs of the previous one
arrived), so every input frame must yield ~alerts, ~status and ~edges with its stamp."""
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
from sensor_msgs.msg import Imu
from sensor_msgs.msg import PointField
from std_srvs.srv import Trigger

from twv_rostest_utils import (CAM_FRAME, Detector, cloud_array, cloud_fields, crop, image_msg,
                               info_msg, kv, stamp, texture)

ENCODINGS = ["mono8", "mono16", "rgb8", "bgr8", "rgba8", "bgra8"]


class NodeIoTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_node_io")
        cls.d = Detector()
        cls.tex = texture()
        cls.t = 100.0
        cls.i = 0
        assert cls.d.wait_connected(), "detector did not connect"

    def next_frame(self, encoding="mono8", gray=None, dt=0.05, t=None):
        cls = type(self)
        cls.t = cls.t + dt if t is None else t
        cls.i += 1
        g = crop(self.tex, cls.i) if gray is None else gray
        s = stamp(cls.t)
        return image_msg(g, s, encoding), info_msg(s)

    def test_01_every_frame_every_encoding(self):
        for enc in ENCODINGS:
            for _ in range(3):
                img, info = self.next_frame(enc)
                out = self.d.frame(img, info, need=("alerts", "status", "edges", "odom"))
                for name in ("alerts", "status", "edges", "odom"):
                    self.assertIsNotNone(out[name], "%s: no ~%s for stamp %s" %
                                         (enc, name, img.header.stamp.to_sec()))
                a, st, e, od = out["alerts"], out["status"], out["edges"], out["odom"]
                self.assertEqual(a.header.frame_id, "odom")
                self.assertEqual(st.header.frame_id, CAM_FRAME)
                self.assertEqual(e.header.frame_id, CAM_FRAME)
                self.assertGreater(st.edge_points, 50, enc)
                self.assertGreater(st.total_ms, 0.0)
                self.assertGreaterEqual(st.total_ms, st.edges_ms)
                self.assertEqual(e.width * e.height, st.edge_points)
                # odometry frames as in DESIGN.md (base_frame defaults to the camera frame)
                self.assertEqual(od.header.frame_id, "odom")
                self.assertEqual(od.child_frame_id, CAM_FRAME)
                q = od.pose.pose.orientation
                self.assertAlmostEqual(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w, 1.0, 5)
        # every alerts message exactly once per frame
        self.assertTrue(all(c == 1 for c in self.d.alert_count.values()))

    def test_02_edge_cloud_layout(self):
        img, info = self.next_frame()
        out = self.d.frame(img, info, need=("edges", "status"))
        e = out["edges"]
        self.assertIsNotNone(e)
        self.assertEqual(cloud_fields(e)[:5], [("x", 0, PointField.FLOAT32),
                                               ("y", 4, PointField.FLOAT32),
                                               ("z", 8, PointField.FLOAT32),
                                               ("inv_depth", 12, PointField.FLOAT32),
                                               ("inv_depth_sigma", 16, PointField.FLOAT32)])
        self.assertEqual(cloud_fields(e)[5:], [("matches", 20, PointField.UINT32),
                                               ("label", 24, PointField.UINT8)])
        pts = cloud_array(e)
        self.assertGreater(len(pts), 50)
        f = info.K[0]
        known = np.isfinite(pts["inv_depth"])
        # unknown depth: unit depth along the pixel ray, inside the image
        self.assertTrue(np.allclose(pts["z"][~known], 1.0))
        u = pts["x"] / pts["z"] * f + info.K[2]
        v = pts["y"] / pts["z"] * f + info.K[5]
        self.assertTrue(np.all((u > -1) & (u < 321) & (v > -1) & (v < 241)))
        # known depth: z = 1 / inv_depth
        if known.any():
            self.assertTrue(np.allclose(pts["z"][known] * pts["inv_depth"][known], 1.0, rtol=1e-4))
        self.assertTrue(np.all(pts["label"] <= 2))

    def test_03_tf_odom_to_camera(self):
        img, info = self.next_frame()
        self.assertIsNotNone(self.d.frame(img, info)["alerts"])
        t0 = time.time()
        found = None
        while time.time() - t0 < 3.0 and found is None:
            with self.d.lock:
                for tr in self.d.tf:
                    if tr.header.stamp == img.header.stamp:
                        found = tr
            time.sleep(0.02)
        self.assertIsNotNone(found, "no tf with the image stamp")
        self.assertEqual(found.header.frame_id, "odom")
        self.assertEqual(found.child_frame_id, CAM_FRAME)

    def test_04_black_and_saturated_frames(self):
        for value in (0, 255):
            gray = np.full((240, 320), value, np.uint8)
            img, info = self.next_frame(gray=gray)
            out = self.d.frame(img, info, need=("alerts", "status", "edges"))
            self.assertIsNotNone(out["alerts"], "no alerts for a frame of value %d" % value)
            self.assertEqual(len(out["alerts"].alerts), 0)
            self.assertEqual(out["status"].edge_points, 0)
            self.assertEqual(out["edges"].width, 0)
        img, info = self.next_frame()
        self.assertGreater(self.d.frame(img, info)["status"].edge_points, 50)

    def test_05_timestamps(self):
        img, info = self.next_frame()
        st = self.d.frame(img, info)["status"]
        self.assertIsNotNone(st)
        dropped0 = st.frames_dropped
        # duplicated stamp: skipped (no second output), counted as dropped
        img2, info2 = image_msg(crop(self.tex, 7), img.header.stamp), info_msg(img.header.stamp)
        self.d.send(img2, info2)
        img, info = self.next_frame()
        st = self.d.frame(img, info)["status"]
        self.assertIsNotNone(st)
        self.assertEqual(self.d.alert_count[img2.header.stamp.to_nsec()], 1)
        self.assertEqual(st.frames_dropped, dropped0 + 1)
        self.assertEqual(st.reset_reason, "")
        # backwards: clean reset, still publishing
        img, info = self.next_frame(dt=-0.5037)
        st = self.d.frame(img, info)["status"]
        self.assertIsNotNone(st, "no output after a backwards stamp")
        self.assertNotEqual(st.reset_reason, "")
        img, info = self.next_frame()
        st = self.d.frame(img, info)["status"]
        self.assertIsNotNone(st)
        self.assertEqual(st.reset_reason, "")
        # forward jump > max_time_gap_s (1 s)
        img, info = self.next_frame(dt=2.5)
        st = self.d.frame(img, info)["status"]
        self.assertIsNotNone(st, "no output after a stamp jump")
        self.assertNotEqual(st.reset_reason, "")

    def test_06_reset_service(self):
        rospy.wait_for_service("/thin_wire_vo/reset", timeout=5.0)
        res = rospy.ServiceProxy("/thin_wire_vo/reset", Trigger)()
        self.assertTrue(res.success)
        img, info = self.next_frame()
        st = self.d.frame(img, info)["status"]
        self.assertIsNotNone(st)
        self.assertEqual(st.reset_reason, "reset service")
        img, info = self.next_frame()
        self.assertEqual(self.d.frame(img, info)["status"].reset_reason, "")

    def test_07_burst_drops_are_counted(self):
        """Frames sent faster than processed are dropped by the queue of 1, never queued;
        every frame is either answered or counted in frames_dropped."""
        img, info = self.next_frame()
        dropped0 = self.d.frame(img, info)["status"].frames_dropped
        big = texture(1280, 960, seed=3)
        n, stamps = 15, []
        for k in range(n):
            type(self).t += 0.05
            s = stamp(type(self).t)
            stamps.append(s)
            self.d.send(image_msg(crop(big, k, 1280, 960), s), info_msg(s, 1280, 960))
        last = self.d.wait_for(self.d.status, stamps[-1], timeout=15.0)
        self.assertIsNotNone(last, "the newest frame of a burst must be processed")
        time.sleep(0.2)
        answered = sum(1 for s in stamps if s.to_nsec() in self.d.alerts)
        self.assertEqual(answered + (last.frames_dropped - dropped0), n)
        rospy.loginfo("burst: %d of %d frames processed, %d dropped", answered, n,
                      last.frames_dropped - dropped0)

    def test_08_imu_diagnostics(self):
        # use_imu is true and no IMU was published: WARN, still publishing
        img, info = self.next_frame(dt=0.05)
        self.assertIsNotNone(self.d.frame(img, info)["alerts"])
        s = self.d.wait_diag(lambda s: s.level == 1 and "IMU" in s.message)
        self.assertIsNotNone(s, "diagnostics should warn about the missing IMU")
        # IMU in its own frame, mounted through a static tf: the node must use that rotation
        from geometry_msgs.msg import TransformStamped
        from tf2_msgs.msg import TFMessage
        mount = TransformStamped()
        mount.header.stamp = rospy.Time.now()
        mount.header.frame_id, mount.child_frame_id = CAM_FRAME, "imu_link"
        mount.transform.rotation.x, mount.transform.rotation.w = 0.70710678, 0.70710678
        tf_static = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
        tf_static.publish(TFMessage(transforms=[mount]))
        time.sleep(0.5)
        imu_pub = rospy.Publisher("/imu", Imu, queue_size=100)
        t0 = time.time()
        while imu_pub.get_num_connections() == 0 and time.time() - t0 < 5:
            time.sleep(0.05)
        self.d.clear_diag()
        # 100 Hz IMU with frames at 20 Hz, until diagnostics report OK (or 8 s). The IMU runs
        # a little ahead of the images, as drivers do: the pipeline needs samples covering each
        # frame interval, else it runs visual-only and warns.
        t_imu = type(self).t + 0.06
        s, k, t0 = None, 0, time.time()
        while s is None and time.time() - t0 < 8.0:
            m = Imu()
            m.header.stamp = stamp(t_imu + 0.01 * k)
            m.header.frame_id = "imu_link"
            m.linear_acceleration.z = 9.81
            imu_pub.publish(m)
            if k % 5 == 0:
                img, info = self.next_frame(dt=0.05)
                self.d.send(img, info)
            k += 1
            time.sleep(0.01)
            with self.d.lock:
                s = next((d for d in self.d.diag if d.level == 0 and
                          int(kv(d, "imu samples received")) >= 100), None)
        self.assertIsNotNone(s, "diagnostics should be OK while IMU samples arrive")
        self.assertLessEqual(int(kv(s, "imu samples received")), k)
        self.assertEqual(kv(s, "imu -> camera extrinsic"), "tf imu_link -> " + CAM_FRAME)

    def test_09_on_demand_outputs(self):
        """~debug_image, ~markers, ~path, ~wires are built only with subscribers."""
        from nav_msgs.msg import Path
        from sensor_msgs.msg import Image, PointCloud2
        from visualization_msgs.msg import MarkerArray
        got = {}

        def keep(name):
            def cb(m):
                got.setdefault(name, []).append(m)
            return cb
        subs = [rospy.Subscriber("/thin_wire_vo/debug_image", Image, keep("debug")),
                rospy.Subscriber("/thin_wire_vo/markers", MarkerArray, keep("markers")),
                rospy.Subscriber("/thin_wire_vo/path", Path, keep("path")),
                rospy.Subscriber("/thin_wire_vo/wires", PointCloud2, keep("wires"))]
        t0 = time.time()
        while time.time() - t0 < 5 and not all(s.get_num_connections() for s in subs):
            time.sleep(0.05)
        time.sleep(0.3)
        for _ in range(3):
            img, info = self.next_frame()
            self.assertIsNotNone(self.d.frame(img, info)["alerts"])
        t0 = time.time()
        while time.time() - t0 < 5 and not all(
                any(m.header.stamp == img.header.stamp for m in got.get(k, []))
                for k in ("debug", "path", "wires")):
            time.sleep(0.02)
        dbg = [m for m in got.get("debug", []) if m.header.stamp == img.header.stamp]
        self.assertTrue(dbg, "no ~debug_image for the last frame")
        self.assertEqual((dbg[0].encoding, dbg[0].width, dbg[0].height), ("bgr8", 320, 240))
        self.assertEqual(dbg[0].header.frame_id, CAM_FRAME)
        px = np.frombuffer(bytes(dbg[0].data), np.uint8).reshape(240, 320, 3).astype(int)
        # edge points are drawn in colour on the grey image
        self.assertGreater(int(np.count_nonzero(px.max(axis=2) - px.min(axis=2) > 60)), 50)
        path = [m for m in got.get("path", []) if m.header.stamp == img.header.stamp]
        self.assertTrue(path, "no ~path")
        self.assertEqual(path[0].header.frame_id, "odom")
        self.assertGreater(len(path[0].poses), 3)
        self.assertTrue(got.get("markers"), "no ~markers")
        self.assertEqual(got["markers"][-1].markers[0].action, 3)  # DELETEALL first
        self.assertTrue(any(m.header.frame_id == "odom" for m in got.get("wires", [])))
        for s in subs:
            s.unregister()

    def test_10_frame_waits_for_late_imu(self):
        """The IMU samples up to an image's stamp arrive 30 ms after the image (another
        connection, a driver's latency): the frame waits for them (~imu_wait_s) and is fused
        with the IMU instead of running visual-only. When the IMU stops, a frame is processed
        without waiting."""
        imu_pub = rospy.Publisher("/imu", Imu, queue_size=100)
        t0 = time.time()
        while imu_pub.get_num_connections() == 0 and time.time() - t0 < 5:
            time.sleep(0.05)
        waited0 = None
        s = self.d.last_diag()
        if s is not None:
            waited0 = int(kv(s, "frames that waited for the IMU"))
        T = type(self).t + 0.2
        frames = []
        for k in range(80):  # 100 Hz IMU lagging 30 ms, a frame every 50 ms
            T += 0.01
            m = Imu()
            m.header.stamp = stamp(T - 0.03)
            m.header.frame_id = "imu_link"
            m.linear_acceleration.z = 9.81
            imu_pub.publish(m)
            if k % 5 == 4:
                img, info = self.next_frame(t=T)
                self.d.send(img, info)
                frames.append(img.header.stamp)
            time.sleep(0.01)
        for k in range(1, 6):  # the IMU catches up with the last frame
            m = Imu()
            m.header.stamp = stamp(T - 0.03 + 0.01 * k)
            m.header.frame_id = "imu_link"
            m.linear_acceleration.z = 9.81
            imu_pub.publish(m)
        st = [self.d.wait_for(self.d.status, t) for t in frames]
        self.assertTrue(all(x is not None for x in st), "frames without ~status")
        self.assertTrue(all(self.d.wait_for(self.d.alerts, t) is not None for t in frames))
        active = [x.imu_active for x in st[2:]]
        self.assertGreaterEqual(sum(active), len(active) - 1,
                                "frames fused without their IMU interval: %s" % active)
        s = self.d.wait_diag(lambda d: int(kv(d, "frames that waited for the IMU")) >=
                             (waited0 or 0) + len(frames) - 2)
        self.assertIsNotNone(s, "diagnostics should count the frames that waited for the IMU")
        # The IMU has stopped: the next frame is answered at once (no wait for samples that
        # will not come), visual-only.
        time.sleep(0.6)
        img, info = self.next_frame(dt=0.05)
        t1 = time.time()
        r = self.d.frame(img, info, timeout=3.0)
        self.assertIsNotNone(r["alerts"])
        self.assertFalse(r["status"].imu_active)
        rospy.loginfo("late IMU: %d of %d frames fused; answer without IMU after %.0f ms",
                      sum(active), len(active), 1000 * (time.time() - t1))


if __name__ == "__main__":
    rostest.rosrun("thin_wire_vo", "test_node_io", NodeIoTest, sys.argv)
