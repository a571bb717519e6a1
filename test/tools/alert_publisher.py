"""Shared by the alert tool tests: a WireAlertArray publisher that is ready to send.

The scripted publishers of test_print_alerts.sh and test_alert_cues.sh import this (the
test puts test/tools on PYTHONPATH) so that no message is sent before the node under test
has subscribed.
"""
import time

import rospy
from thin_wire_vo.msg import WireAlertArray


def connected_publisher(topic="/thin_wire_vo/alerts", queue_size=100, timeout_s=10.0):
    """Starts a ROS node and returns a publisher on `topic` once a subscriber is connected
    (or after timeout_s), plus a short settling pause."""
    rospy.init_node("alert_script", anonymous=True)
    pub = rospy.Publisher(topic, WireAlertArray, queue_size=queue_size)
    t_end = time.time() + timeout_s
    while pub.get_num_connections() == 0 and time.time() < t_end:
        time.sleep(0.05)
    time.sleep(0.3)
    return pub
