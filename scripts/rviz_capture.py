#!/usr/bin/python3
"""Helper of scripts/rviz_screenshot.sh (run under xvfb-run): opens rviz (its Python
bindings, the same VisualizationFrame as the rviz program) with a config, waits until the
detector's topics have delivered data and the displays have rendered it, checks every
display's status, and saves a screenshot of the X screen (ImageMagick `import`).

Exit 0: screenshot written and no display in Error. Exit 1: a display reports an error, or
required topics never delivered (a screenshot is still written when possible)."""
import argparse
import os
import subprocess
import sys
import time

import rospy
from python_qt_binding.QtCore import QTimer
from python_qt_binding.QtWidgets import QApplication
from rviz import bindings as rviz

REQUIRED = {  # topic: message type, a display of the config shows each
    "/thin_wire_vo/edges": "sensor_msgs/PointCloud2",
    "/thin_wire_vo/path": "nav_msgs/Path",
    "/thin_wire_vo/debug_image": "sensor_msgs/Image",
    "/tf": "tf2_msgs/TFMessage",
}
OPTIONAL = {  # only once the detector has confirmed a wire
    "/thin_wire_vo/wires": "sensor_msgs/PointCloud2",
    "/thin_wire_vo/markers": "visualization_msgs/MarkerArray",
}


def statuses(display):
    """(level word, [(name, text)]) of a display's status list; level '' if none yet."""
    for k in range(display.numChildren()):
        c = display.childAt(k)
        name = str(c.getName())
        if name.startswith("Status:"):
            entries = [(str(c.childAt(j).getName()), str(c.childAt(j).getValue()))
                       for j in range(c.numChildren())]
            return name.split(":", 1)[1].strip(), entries
    return "", []


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--timeout", type=float, default=90.0, help="s to wait for data")
    ap.add_argument("--settle", type=float, default=4.0,
                    help="s to let rviz render after the last required topic delivered")
    ap.add_argument("--after", type=float, default=0.0,
                    help="s of data to wait for before the screenshot (walk further in)")
    args = ap.parse_args()

    import roslib.message
    app = QApplication(sys.argv[:1])
    frame = rviz.VisualizationFrame()
    frame.setSplashPath("")
    frame.initialize()
    reader, config = rviz.YamlConfigReader(), rviz.Config()
    reader.readFile(config, args.config)
    frame.load(config)
    frame.setWindowTitle("thin_wire_vo - rviz")
    frame.showMaximized()
    root = frame.getManager().getRootDisplayGroup()

    rospy.init_node("rviz_capture", anonymous=True, disable_signals=True)
    first, count = {}, {}

    def make_cb(topic):
        def cb(_msg):
            first.setdefault(topic, time.time())
            count[topic] = count.get(topic, 0) + 1
        return cb

    subs = [rospy.Subscriber(t, roslib.message.get_message_class(ty), make_cb(t), queue_size=1)
            for t, ty in list(REQUIRED.items()) + list(OPTIONAL.items())]
    t0 = time.time()
    state = {"rc": None}

    def report_and_quit(rc, why):
        lines = []
        errors = []
        for i in range(root.numDisplays()):
            d = root.getDisplayAt(i)
            level, entries = statuses(d)
            enabled = bool(d.getValue())
            text = "; ".join("%s: %s" % e for e in entries)
            lines.append("  %-40s %-8s %s" % (str(d.getName())[:40], level or "-",
                                               text if len(text) < 300 else text[:297] + "..."))
            if enabled and level == "Error":
                errors.append(str(d.getName()))
        print("[rviz_capture] display statuses:")
        print("\n".join(lines))
        print("[rviz_capture] messages received: " +
              ", ".join("%s %d" % (t, count.get(t, 0)) for t in list(REQUIRED) + list(OPTIONAL)))
        shot = subprocess.run(["import", "-window", "root", args.out],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if shot.returncode != 0 or not os.path.exists(args.out):
            print("[rviz_capture] screenshot failed: " + shot.stdout.strip())
            rc = 1
        else:
            print("[rviz_capture] screenshot: %s" % args.out)
        if errors:
            print("[rviz_capture] ERROR: displays in error: " + ", ".join(errors))
            rc = 1
        if why:
            print("[rviz_capture] " + why)
        state["rc"] = rc
        for s in subs:
            s.unregister()
        app.quit()

    def poll():
        now = time.time()
        missing = [t for t in REQUIRED if t not in first]
        if missing:
            if now - t0 > args.timeout:
                report_and_quit(1, "ERROR: no data within %.0f s on: %s" % (args.timeout,
                                                                           " ".join(missing)))
                return
        else:
            ready = max(first[t] for t in REQUIRED)
            data_for = now - min(first[t] for t in REQUIRED)
            if now - ready >= args.settle and data_for >= args.after:
                # A display error that lasts while data flows is real (start-up ones pass).
                errs = [str(root.getDisplayAt(i).getName()) for i in range(root.numDisplays())
                        if bool(root.getDisplayAt(i).getValue())
                        and statuses(root.getDisplayAt(i))[0] == "Error"]
                if not errs or now - ready >= args.settle + 10.0 or now - t0 > args.timeout:
                    report_and_quit(0, "")
                    return
        QTimer.singleShot(250, poll)

    QTimer.singleShot(500, poll)
    app.exec_()
    rospy.signal_shutdown("done")
    sys.exit(state["rc"] if state["rc"] is not None else 1)


if __name__ == "__main__":
    main()
