"""Helpers shared by the thin_wire_vo rostest nodes: synthetic frames, message builders and
a collector that waits, frame by frame, for the detector's outputs (lock-step, so a slow
machine never drops frames at the detector's queue of 1)."""
import math
import threading
import time

import numpy as np
import rospy
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image, PointCloud2
from tf2_msgs.msg import TFMessage
from thin_wire_vo.msg import TrackingStatus, WireAlertArray

CAM_FRAME = "cam_optical"


def texture(width=320, height=240, seed=1, margin=64):
    """A grey canvas larger than the frame, with random rectangles and a few thin dark
    lines; frames are crops of it shifted by a few px (fake motion)."""
    rng = np.random.RandomState(seed)
    h, w = height + 2 * margin, width + 2 * margin
    img = np.full((h, w), 128, np.uint8)
    for _ in range(int(w * h / 2500)):
        x0, y0 = rng.randint(0, w - 8), rng.randint(0, h - 8)
        x1, y1 = x0 + rng.randint(6, 60), y0 + rng.randint(6, 60)
        img[y0:y1, x0:x1] = rng.randint(20, 236)
    for k in range(3):  # thin dark "wires"
        y = margin + (k + 1) * height // 4
        img[y:y + 2, :] = 15
    return img


def crop(tex, i, width=320, height=240, margin=64):
    dx = margin + (i % 32) - 16
    return np.ascontiguousarray(tex[margin:margin + height, dx:dx + width])


def image_msg(gray, stamp, encoding="mono8", frame_id=CAM_FRAME):
    m = Image()
    m.header.stamp = stamp
    m.header.frame_id = frame_id
    m.height, m.width = gray.shape[:2]
    m.encoding = encoding
    m.is_bigendian = 0
    if encoding == "mono8":
        data = gray
    elif encoding == "mono16":
        data = (gray.astype(np.uint16) * 257).astype("<u2")
    elif encoding in ("rgb8", "bgr8"):
        data = np.dstack([gray] * 3)
    elif encoding in ("rgba8", "bgra8"):
        data = np.dstack([gray] * 3 + [np.full_like(gray, 255)])
    elif encoding == "32FC1":
        data = gray.astype("<f4")
    elif encoding == "bayer_rggb8":
        data = gray
    else:
        raise ValueError(encoding)
    data = np.ascontiguousarray(data)
    m.step = int(data.strides[0])
    m.data = data.tobytes()
    return m


def info_msg(stamp, width=320, height=240, fx=None, frame_id=CAM_FRAME):
    m = CameraInfo()
    m.header.stamp = stamp
    m.header.frame_id = frame_id
    m.width, m.height = width, height
    f = 0.8 * width if fx is None else fx
    m.K = [f, 0, width / 2.0, 0, f, height / 2.0, 0, 0, 1]
    m.P = [f, 0, width / 2.0, 0, 0, f, height / 2.0, 0, 0, 0, 1, 0]
    m.R = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    m.distortion_model = "plumb_bob"
    m.D = [0.0] * 5
    return m


class Detector(object):
    """Publishes frames to the detector and collects its outputs by image stamp."""

    def __init__(self, ns="/thin_wire_vo", image_topic="/image", info_topic="/camera_info"):
        self.ns = ns
        self.lock = threading.Lock()
        self.alerts, self.status, self.edges, self.odom = {}, {}, {}, {}
        self.alert_count = {}
        self.tf = []
        self.diag = []
        self.image_pub = rospy.Publisher(image_topic, Image, queue_size=100)
        self.info_pub = rospy.Publisher(info_topic, CameraInfo, queue_size=100)
        self.subs = [
            rospy.Subscriber(ns + "/alerts", WireAlertArray, self._on_alerts),
            rospy.Subscriber(ns + "/status", TrackingStatus, self._store(self.status)),
            rospy.Subscriber(ns + "/edges", PointCloud2, self._store(self.edges)),
            rospy.Subscriber(ns + "/odometry", Odometry, self._store(self.odom)),
            rospy.Subscriber("/tf", TFMessage, self._on_tf),
            rospy.Subscriber("/diagnostics", DiagnosticArray, self._on_diag),
        ]

    def _store(self, table):
        def cb(msg):
            with self.lock:
                table[msg.header.stamp.to_nsec()] = msg
        return cb

    def _on_alerts(self, msg):
        k = msg.header.stamp.to_nsec()
        with self.lock:
            self.alerts[k] = msg
            self.alert_count[k] = self.alert_count.get(k, 0) + 1

    def _on_tf(self, msg):
        with self.lock:
            self.tf.extend(msg.transforms)

    def _on_diag(self, msg):
        with self.lock:
            for s in msg.status:
                if s.name == self.ns.strip("/") + ": pipeline":
                    self.diag.append(s)

    def wait_connected(self, timeout=20.0):
        t0 = time.time()
        while time.time() - t0 < timeout and not rospy.is_shutdown():
            if (self.image_pub.get_num_connections() > 0 and
                    self.info_pub.get_num_connections() > 0 and
                    all(s.get_num_connections() > 0 for s in self.subs[:3])):
                time.sleep(0.3)
                return True
            time.sleep(0.05)
        return False

    def send(self, image, info):
        self.info_pub.publish(info)
        self.image_pub.publish(image)

    def wait_for(self, table, stamp, timeout=8.0):
        k = stamp.to_nsec()
        t0 = time.time()
        while time.time() - t0 < timeout and not rospy.is_shutdown():
            with self.lock:
                if k in table:
                    return table[k]
            time.sleep(0.005)
        return None

    def frame(self, image, info, need=("alerts", "status"), timeout=8.0):
        """Sends one frame and waits for the listed outputs; returns dict name->msg (None if
        it did not come)."""
        k = image.header.stamp.to_nsec()
        with self.lock:  # a stamp may be re-used on purpose (backwards); forget old answers
            for table in (self.alerts, self.status, self.edges, self.odom):
                table.pop(k, None)
        self.send(image, info)
        out = {}
        for name in need:
            out[name] = self.wait_for(getattr(self, name), image.header.stamp, timeout)
        return out

    def last_diag(self):
        with self.lock:
            return self.diag[-1] if self.diag else None

    def wait_diag(self, pred, timeout=6.0):
        t0 = time.time()
        while time.time() - t0 < timeout and not rospy.is_shutdown():
            with self.lock:
                for s in reversed(self.diag):
                    if pred(s):
                        return s
            time.sleep(0.02)
        return None

    def clear_diag(self):
        with self.lock:
            self.diag = []


def cloud_fields(cloud):
    return [(f.name, f.offset, f.datatype) for f in cloud.fields]


def cloud_array(cloud):
    """Structured numpy view of the ~edges cloud (layout documented in conversions.h)."""
    dt = np.dtype({"names": ["x", "y", "z", "inv_depth", "inv_depth_sigma", "matches", "label"],
                   "formats": ["<f4", "<f4", "<f4", "<f4", "<f4", "<u4", "u1"],
                   "offsets": [0, 4, 8, 12, 16, 20, 24], "itemsize": cloud.point_step})
    return np.frombuffer(bytes(cloud.data), dtype=dt, count=cloud.width * cloud.height)


def kv(status, key):
    for v in status.values:
        if v.key == key:
            return v.value
    return None


def stamp(t):
    return rospy.Time.from_sec(t)


__all__ = ["texture", "crop", "image_msg", "info_msg", "Detector", "cloud_fields",
           "cloud_array", "kv", "stamp", "CAM_FRAME", "math"]
