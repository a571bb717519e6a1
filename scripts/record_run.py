#!/usr/bin/python3
"""Records the detector's live outputs in process_dataset's file formats, so `evaluate`
scores a live/replayed run exactly like an offline one.

    rosrun thin_wire_vo record_run.py OUT_DIR [node_ns]     (node_ns default /thin_wire_vo)

Writes OUT_DIR/trajectory.tum (odometry pose of the camera frame in odom), alerts.csv,
timing.csv (one row per ~status message) and summary.json (rewritten every second).
"""
import json
import math
import os
import sys

import rospy
from nav_msgs.msg import Odometry
from thin_wire_vo.msg import TrackingStatus, WireAlertArray


class Recorder:
    def __init__(self, out, ns):
        os.makedirs(out, exist_ok=True)
        self.out = out
        self.traj = open(os.path.join(out, "trajectory.tum"), "w")
        self.alerts = open(os.path.join(out, "alerts.csv"), "w")
        self.alerts.write("t,id,level,distance,bearing,height,time_to_contact,confidence\n")
        self.timing = open(os.path.join(out, "timing.csv"), "w")
        self.timing.write("stamp,edges_ms,tracking_ms,mapping_ms,imu_ms,wires_ms,total_ms,"
                          "edge_points,matched_points,state,scale,gravity_known\n")
        self.frames = 0
        self.tracked = 0
        self.alert_frames = 0
        self.resets = []
        self.last = {}
        rospy.Subscriber(ns + "/odometry", Odometry, self.on_odom, queue_size=100)
        rospy.Subscriber(ns + "/alerts", WireAlertArray, self.on_alerts, queue_size=100)
        rospy.Subscriber(ns + "/status", TrackingStatus, self.on_status, queue_size=100)
        rospy.Timer(rospy.Duration(1.0), self.write_summary)
        rospy.on_shutdown(self.close)

    def on_odom(self, m):
        p, q = m.pose.pose.position, m.pose.pose.orientation
        self.traj.write("%.9f %.6f %.6f %.6f %.7f %.7f %.7f %.7f\n" % (
            m.header.stamp.to_sec(), p.x, p.y, p.z, q.x, q.y, q.z, q.w))
        self.traj.flush()

    def on_alerts(self, m):
        t = m.header.stamp.to_sec()
        if m.alerts:
            self.alert_frames += 1
        for a in m.alerts:
            ttc = "inf" if math.isinf(a.time_to_contact) else "%.3f" % a.time_to_contact
            self.alerts.write("%.9f,%d,%d,%.3f,%.4f,%.3f,%s,%.3f\n" % (
                t, a.id, a.level, a.distance, a.bearing, a.height, ttc, a.confidence))
        self.alerts.flush()

    def on_status(self, s):
        self.frames += 1
        if s.state == TrackingStatus.STATE_TRACKING:
            self.tracked += 1
        if s.reset_reason:
            self.resets.append({"t": s.header.stamp.to_sec(), "reason": s.reset_reason})
        self.timing.write("%.9f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%d,%d,%d,%.5f,%d\n" % (
            s.header.stamp.to_sec(), s.edges_ms, s.tracking_ms, s.mapping_ms, s.imu_ms,
            s.wires_ms, s.total_ms, s.edge_points, s.matched_points, s.state, s.scale,
            1 if s.gravity_known else 0))
        self.timing.flush()
        self.last = {"scale": s.scale, "scale_source": s.scale_source,
                     "scale_confidence": s.scale_confidence, "gravity_known": s.gravity_known,
                     "frames_dropped": s.frames_dropped}

    def write_summary(self, _=None):
        summary = {"source": "record_run.py (live topics)", "frames_total": self.frames,
                   "frames_processed": self.frames, "frames_tracked": self.tracked,
                   "alert_frames": self.alert_frames, "resets": self.resets}
        summary.update(self.last)
        with open(os.path.join(self.out, "summary.json"), "w") as f:
            json.dump(summary, f, indent=2)

    def close(self):
        self.write_summary()
        for f in (self.traj, self.alerts, self.timing):
            f.close()


if __name__ == "__main__":
    rospy.init_node("record_run")
    args = rospy.myargv(sys.argv)
    if len(args) < 2:
        sys.exit("usage: record_run.py OUT_DIR [node_ns]")
    Recorder(args[1], args[2] if len(args) > 2 else "/thin_wire_vo")
    rospy.spin()
