#!/usr/bin/python3
"""rostest: the nodelet (started through launch/thin_wire_vo.launch, camera_info remapped to
a topic outside the image namespace) survives bad input: each bad frame is skipped with a
diagnostics ERROR naming the reason, and the next good frame is processed. Also checks the
odom -> base_frame tf with a static base -> camera mount, and that a second detector whose
camera frame already has a tf parent does not publish a competing transform."""
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage

from twv_rostest_utils import (CAM_FRAME, Detector, crop, image_msg, info_msg, kv, stamp,
                               texture)

IMAGE = "/cam/image_raw"
INFO = "/cam_calib/camera_info"  # not beside the image topic: needs the launch remap


def static_tf(parent, child, x, stamp_now):
    t = TransformStamped()
    t.header.stamp = stamp_now
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x = x
    t.transform.translation.z = 0.1
    # camera optical frame (z forward, x right, y down) on a base with x forward, z up
    t.transform.rotation.x, t.transform.rotation.y = -0.5, 0.5
    t.transform.rotation.z, t.transform.rotation.w = -0.5, 0.5
    return t


class BadInputTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_bad_input")
        cls.tf_static = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
        now = rospy.Time.now()
        cls.tf_static.publish(TFMessage(transforms=[
            static_tf("base_link", CAM_FRAME, 0.05, now),
            static_tf("rig", "cam2_optical", 0.0, now)]))
        cls.d = Detector(ns="/thin_wire_vo", image_topic=IMAGE, info_topic=INFO)
        cls.tex = texture()
        cls.t = 50.0
        cls.i = 0
        assert cls.d.wait_connected(), "nodelet did not connect (launch file remaps?)"

    def good(self, width=320, height=240):
        cls = type(self)
        cls.t += 0.05
        cls.i += 1
        s = stamp(cls.t)
        tex = self.tex if width == 320 else texture(width, height, seed=5)
        return image_msg(crop(tex, cls.i, width, height), s), info_msg(s, width, height)

    def expect_processed(self, img, info, what):
        out = self.d.frame(img, info, need=("alerts", "status"))
        self.assertIsNotNone(out["alerts"], "no ~alerts for the good frame after " + what)
        return out["status"]

    def expect_skipped(self, img, info, reason):
        self.d.send(img, info)
        s = self.d.wait_diag(lambda s: s.level == 2 and reason in s.message)
        self.assertIsNotNone(s, "diagnostics should report ERROR '%s'" % reason)
        self.assertIsNone(self.d.wait_for(self.d.alerts, img.header.stamp, timeout=0.3),
                          "a bad frame must not be processed")
        self.d.clear_diag()

    def test_01_good_frames_through_launch_file(self):
        for _ in range(3):
            img, info = self.good()
            st = self.expect_processed(img, info, "start")
            self.assertGreater(st.edge_points, 50)

    def test_02_unsupported_encodings(self):
        for enc in ("32FC1", "bayer_rggb8"):
            img, info = self.good()
            bad = image_msg(crop(self.tex, 3), img.header.stamp, enc)
            self.expect_skipped(bad, info, "unsupported image encoding '%s'" % enc)
            img, info = self.good()
            self.expect_processed(img, info, enc)

    def test_03_zero_size_image(self):
        img, info = self.good()
        img.width = img.height = img.step = 0
        img.data = b""
        self.expect_skipped(img, info, "zero-size image")
        self.expect_processed(*self.good(), what="zero-size image")

    def test_04_bad_camera_info(self):
        for fx in (0.0, float("nan")):
            img, info = self.good()
            info.K = [fx, 0, 160, 0, fx, 120, 0, 0, 1]
            self.expect_skipped(img, info, "invalid focal length")
            self.expect_processed(*self.good(), what="fx=%s" % fx)
        img, info = self.good()
        info.width = info.height = 0
        self.expect_skipped(img, info, "zero image size")
        self.expect_processed(*self.good(), what="zero-size camera_info")

    def test_05_size_change_mid_stream(self):
        self.expect_processed(*self.good(), what="start")
        img, info = self.good(160, 120)
        st = self.expect_processed(img, info, "size change")
        self.assertNotEqual(st.reset_reason, "", "a camera change must re-initialise")
        self.assertGreater(st.edge_points, 10)
        st = self.expect_processed(*self.good(160, 120), what="size change")
        self.assertEqual(st.reset_reason, "")
        st = self.expect_processed(*self.good(), what="size change back")
        self.assertNotEqual(st.reset_reason, "")
        self.assertGreater(st.edge_points, 50)
        # image and camera_info disagreeing on the size: skipped, reported
        img, info = self.good()
        small = image_msg(crop(texture(160, 120, seed=5), 0, 160, 120), img.header.stamp)
        self.expect_skipped(small, info, "differs from camera_info size")
        self.expect_processed(*self.good(), what="size mismatch")
        d = self.d.wait_diag(lambda s: True)
        self.assertIsNotNone(d)
        self.assertGreaterEqual(int(kv(d, "frames skipped (bad input)")), 7)

    def test_06_odometry_and_tf_with_base_frame(self):
        img, info = self.good()
        out = self.d.frame(img, info, need=("alerts", "odom"))
        od = out["odom"]
        self.assertIsNotNone(od, "no ~odometry (tf base_link -> %s not used?)" % CAM_FRAME)
        self.assertEqual(od.header.frame_id, "odom")
        self.assertEqual(od.child_frame_id, "base_link")
        time.sleep(0.3)
        with self.d.lock:
            mine = [t for t in self.d.tf if t.header.stamp == img.header.stamp]
        self.assertTrue(any(t.header.frame_id == "odom" and t.child_frame_id == "base_link"
                            for t in mine), "no tf odom -> base_link")
        with self.d.lock:
            self.assertFalse(any(t.child_frame_id == CAM_FRAME and t.header.frame_id == "odom"
                                 for t in self.d.tf), "odom -> camera must not be published")
        p = od.pose.pose.position
        self.assertTrue(np.isfinite([p.x, p.y, p.z]).all())

    def test_07_no_competing_tf(self):
        d2 = Detector(ns="/twv_second", image_topic="/cam2/image", info_topic="/cam2/camera_info")
        self.assertTrue(d2.wait_connected())
        for k in range(3):
            s = stamp(200.0 + 0.05 * k)
            img = image_msg(crop(self.tex, k), s, frame_id="cam2_optical")
            info = info_msg(s, frame_id="cam2_optical")
            out = d2.frame(img, info, need=("alerts", "odom"))
            self.assertIsNotNone(out["alerts"])
            self.assertIsNotNone(out["odom"])
        time.sleep(0.3)
        with d2.lock:
            self.assertFalse(any(t.child_frame_id == "cam2_optical" for t in d2.tf),
                             "cam2_optical has the tf parent 'rig': must not be re-parented")
        s = d2.wait_diag(lambda s: "tf not published" in s.message)
        self.assertIsNotNone(s, "diagnostics should say why tf is not published")


if __name__ == "__main__":
    rostest.rosrun("thin_wire_vo", "test_bad_input", BadInputTest, sys.argv)
