#!/usr/bin/python3
"""Example integrator node: prints thin_wire_vo alerts the way a person wants to hear them.

    rosrun thin_wire_vo print_alerts.py [alerts_topic]      (default /thin_wire_vo/alerts)

An empty WireAlertArray means "path clear" (the detector publishes one for every processed
frame); if no message arrives for 1 s, the detector is stalled and this says so.
"""
import math
import sys

import rospy
from thin_wire_vo.msg import WireAlert, WireAlertArray

LEVEL = {WireAlert.LEVEL_HEAD: "head height", WireAlert.LEVEL_TORSO: "torso height"}


def describe(a):
    side = ""
    deg = math.degrees(a.bearing)
    if deg > 10:
        side = ", to the left"
    elif deg < -10:
        side = ", to the right"
    ttc = "" if math.isinf(a.time_to_contact) else " - %.1f s" % a.time_to_contact
    return "WIRE ahead - %s - %.1f m%s%s" % (LEVEL.get(a.level, "?"), a.distance, ttc, side)


class Printer:
    def __init__(self, topic):
        self.last_msg = None
        self.active = {}
        self.stalled = False
        rospy.Subscriber(topic, WireAlertArray, self.on_alerts, queue_size=10)
        rospy.Timer(rospy.Duration(0.5), self.watchdog)

    def on_alerts(self, msg):
        self.last_msg = rospy.get_time()
        if self.stalled:
            rospy.loginfo("detector running again")
            self.stalled = False
        now = {}
        for a in msg.alerts:
            now[a.id] = a
            prev = self.active.get(a.id)
            # Speak a new wire at once, then every ~1 m of approach.
            if prev is None or prev.distance - a.distance >= 1.0:
                print("[%.2f] %s" % (msg.header.stamp.to_sec(), describe(a)), flush=True)
            else:
                now[a.id] = prev
        for wid in set(self.active) - set(now):
            print("[%.2f] wire %d clear" % (msg.header.stamp.to_sec(), wid), flush=True)
        self.active = now

    def watchdog(self, _):
        if self.last_msg is not None and rospy.get_time() - self.last_msg > 1.0 and not self.stalled:
            print("detector STALLED: no alerts message for 1 s", flush=True)
            self.stalled = True


if __name__ == "__main__":
    rospy.init_node("print_alerts", anonymous=True)
    args = rospy.myargv(sys.argv)
    Printer(args[1] if len(args) > 1 else "/thin_wire_vo/alerts")
    rospy.spin()
