#!/usr/bin/python3
"""CLI test of `evaluate`: builds a tiny ground-truth folder and run folder by hand (a
straight 10 s walk with a head wire that is alerted, a torso wire that is missed, a side
wire, and two false-alert bursts), then checks the JSON values against numbers computed
here by hand, and that bad input gives a one-line error and a non-zero exit.

usage: test_evaluate.py BUILD_DIR [--keep DIR]"""
import json
import math
import os
import subprocess
import sys
import tempfile

FPS = 30.0
N = 300            # frames, 10 s
SPEED = 1.2        # m/s along world +x
CAM_H = 1.4        # m
HEAD_X, TORSO_X = 8.0, 11.0
T_HEAD, T_TORSO = HEAD_X / SPEED, TORSO_X / SPEED

failures = []


def check(name, got, want, tol=1e-6):
    ok = got is not None and abs(got - want) <= tol
    print(("ok   " if ok else "FAIL ") + f"{name}: got {got}, want {want} +- {tol}")
    if not ok:
        failures.append(name)


def check_true(name, cond, detail=""):
    print(("ok   " if cond else "FAIL ") + name + (f" ({detail})" if detail else ""))
    if not cond:
        failures.append(name)


def quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def rot_from_quat(q):
    w, x, y, z = q
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def quat_from_rot(R):
    """(w, x, y, z) of a rotation matrix (Shepperd: the largest component first)."""
    tr = R[0][0] + R[1][1] + R[2][2]
    if tr > 0:
        w = math.sqrt(1 + tr) / 2
        return (w, (R[2][1] - R[1][2]) / (4 * w), (R[0][2] - R[2][0]) / (4 * w), (R[1][0] - R[0][1]) / (4 * w))
    i = max(range(3), key=lambda k: R[k][k])
    j, k = (i + 1) % 3, (i + 2) % 3
    v = math.sqrt(max(0.0, 1 + R[i][i] - R[j][j] - R[k][k])) / 2
    q = [0.0, 0.0, 0.0]
    q[i] = v
    q[j] = (R[j][i] + R[i][j]) / (4 * v)
    q[k] = (R[k][i] + R[i][k]) / (4 * v)
    w = (R[k][j] - R[j][k]) / (4 * v)
    return (w, q[0], q[1], q[2])


# Camera optical frame looking along world +x: cam x = -y_world, cam y = -z_world, cam z = +x_world.
R_WORLD_CAM = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]
Q_WORLD_CAM = quat_from_rot(R_WORLD_CAM)


def tum_line(t, p, q):
    w, x, y, z = q
    return f"{t:.6f} {p[0]:.9f} {p[1]:.9f} {p[2]:.9f} {x:.9f} {y:.9f} {z:.9f} {w:.9f}\n"


def make_folders(root):
    gt, run = os.path.join(root, "gt"), os.path.join(root, "run")
    os.makedirs(os.path.join(gt, "mav0", "cam0"), exist_ok=True)
    os.makedirs(run, exist_ok=True)
    stamps = [k / FPS for k in range(N)]
    with open(os.path.join(gt, "groundtruth.tum"), "w") as f:
        f.write("# t tx ty tz qx qy qz qw\n")
        for t in stamps:
            f.write(tum_line(t, (SPEED * t, 0.0, CAM_H), Q_WORLD_CAM))
    with open(os.path.join(gt, "mav0", "cam0", "data.csv"), "w") as f:
        f.write("#timestamp [ns],filename\n")
        for k, t in enumerate(stamps):
            f.write(f"{round(t * 1e9)},{k}.png\n")
    ys = [-3.0 + 0.5 * i for i in range(13)]
    with open(os.path.join(gt, "wires.yaml"), "w") as f:
        f.write("wires:\n")
        f.write("  - id: 0\n    diameter_m: 0.004\n    hazard: true\n    level: head\n")
        f.write("    points: [" + ", ".join(f"[{HEAD_X}, {y}, 1.8]" for y in ys) + "]\n")
        f.write(f"    contact_time_s: {T_HEAD:.6f}\n")
        f.write("  - id: 1\n    diameter_m: 0.002\n    hazard: true\n    level: torso\n")
        f.write("    points: [" + ", ".join(f"[{TORSO_X}, {y}, 1.2]" for y in ys) + "]\n")
        f.write(f"    contact_time_s: {T_TORSO:.6f}\n")
        f.write("  - id: 2\n    diameter_m: 0.010\n    hazard: false\n    level: side\n")
        f.write("    points: [[0, 2.5, 1.7], [5, 2.5, 1.6], [12, 2.5, 1.7]]\n")
        f.write("    contact_time_s: null\n")

    # Estimate: GT under a similarity (scale 0.5, yaw 30 deg, offset), with a 1 s tracking gap.
    s, yaw = 0.5, math.radians(30)
    Ryaw = [[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]
    q_yaw = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
    off = (3.0, -2.0, 0.7)
    with open(os.path.join(run, "trajectory.tum"), "w") as f:
        for t in stamps:
            if 5.0 - 1e-9 <= t < 6.0 - 1e-9:
                continue
            p = (SPEED * t, 0.0, CAM_H)
            pe = [s * sum(Ryaw[i][j] * p[j] for j in range(3)) + off[i] for i in range(3)]
            f.write(tum_line(t + 0.004, pe, quat_mul(q_yaw, Q_WORLD_CAM)))  # 4 ms stamp jitter

    # Alerts: head wire track 7 from 3.0 s to 6.5 s at +5 % distance (level wrong before 4 s);
    # false track 9 at 1.0-1.3 s and 1.6-1.7 s (one event: gap 0.3 s < 0.5 s) and 8.0-8.2 s.
    rows, assoc, level_ok, in_band = [], 0, 0, 0
    for k, t in enumerate(stamps):
        if 3.0 - 1e-9 <= t <= 6.5 + 1e-9:
            d_gt = HEAD_X - SPEED * t
            level = 1 if t < 4.0 - 1e-9 else 2
            rows.append(f"{t:.6f},7,{level},{1.05 * d_gt:.6f},0.0,1.8,{d_gt / SPEED:.6f},0.9")
            assoc += 1
            level_ok += level == 2
            in_band += 2.0 <= d_gt <= 6.0
        if (1.0 - 1e-9 <= t <= 1.3 + 1e-9) or (1.6 - 1e-9 <= t <= 1.7 + 1e-9):
            rows.append(f"{t:.6f},9,2,2.0,0.1,1.9,inf,0.5")
        if 8.0 - 1e-9 <= t <= 8.2 + 1e-9:
            rows.append(f"{t:.6f},9,1,5.0,0.1,1.1,4.0,0.5")
    with open(os.path.join(run, "alerts.csv"), "w") as f:
        f.write("t,id,level,distance,bearing,height,time_to_contact,confidence\n")
        f.write("\n".join(rows) + "\n")
    with open(os.path.join(run, "timing.csv"), "w") as f:
        f.write("edges_ms,tracking_ms,total_ms\n")
        for k in range(N):
            f.write(f"5.0,10.0,{20.0 if k % 2 else 20.0}\n")
    return gt, run, {"assoc": assoc, "level_ok": level_ok, "in_band": in_band}


def run_eval(exe, *args):
    p = subprocess.run([exe, *args], capture_output=True, text=True, timeout=60)
    return p.returncode, p.stdout, p.stderr


def expect_error(exe, name, args, fragment):
    rc, out, err = run_eval(exe, *args)
    lines = [l for l in err.splitlines() if l.strip()]
    check_true(f"bad input '{name}' -> non-zero exit", rc != 0, f"rc={rc}")
    check_true(f"bad input '{name}' -> one-line error", len(lines) == 1, repr(err))
    check_true(f"bad input '{name}' -> message mentions '{fragment}'", fragment in err, repr(err))


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    build = sys.argv[1]
    exe = os.path.join(build, "devel", "lib", "thin_wire_vo", "evaluate")
    if not os.path.isfile(exe):
        print(f"evaluate not built at {exe}")
        return 1
    keep = sys.argv[3] if len(sys.argv) > 3 and sys.argv[2] == "--keep" else None
    tmp = tempfile.TemporaryDirectory()
    root = keep or tmp.name
    os.makedirs(root, exist_ok=True)
    gt, run, exp = make_folders(root)
    plots = os.path.join(root, "plots")

    rc, out, err = run_eval(exe, "--groundtruth", gt, "--run", run, "--plots", plots)
    print(out)
    check_true("evaluate exits 0", rc == 0, err)
    with open(os.path.join(run, "eval.json")) as f:
        j = json.load(f)
    span = (N - 1) / FPS
    check("frames", j["frames"], N)
    check("duration_s", j["duration_s"], span, 1e-6)
    check("path_length_m", j["path_length_m"], SPEED * span, 1e-4)
    check("tracked_fraction", j["tracked_fraction"], (N - 30) / N)
    check("ate_sim3_rmse_m", j["ate_sim3_rmse_m"], 0.0, 1e-5)
    check("ate_sim3_percent", j["ate_sim3_percent"], 0.0, 1e-4)
    check("scale_error_percent", j["scale_error_percent"], -50.0, 1e-4)
    check_true("ate_se3_rmse_m large (scale 0.5 not corrected)", j["ate_se3_rmse_m"] > 1.0,
               str(j["ate_se3_rmse_m"]))
    check("rpe_1s_trans_percent", j["rpe_1s_trans_percent"], 50.0, 1e-3)
    check("rpe_1s_rot_deg", j["rpe_1s_rot_deg"], 0.0, 1e-3)
    check("gravity_error_deg", j["gravity_error_deg"], 0.0, 1e-3)
    check("hazard_wires", j["hazard_wires"], 2)
    check("wire_recall", j["wire_recall"], 0.5)
    check("wire_recall_2s", j["wire_recall_2s"], 0.5)
    check("mean_lead_time_s", j["mean_lead_time_s"], T_HEAD - 3.0, 1e-5)
    check("false_alert_events", j["false_alert_events"], 2)
    check("false_alerts_per_10min", j["false_alerts_per_10min"], 2 / span * 600, 1e-6)
    check("distance_error_median_percent", j["distance_error_median_percent"], 5.0, 1e-3)
    check("distance_bias_median_percent", j["distance_bias_median_percent"], 5.0, 1e-3)
    check("distance_error_rows", j["distance_error_rows"], exp["in_band"])
    check("level_accuracy", j["level_accuracy"], exp["level_ok"] / exp["assoc"], 1e-9)
    check("fps_median", j["fps_median"], 50.0, 1e-9)
    w = {x["id"]: x for x in j["wires"]}
    check_true("wire 0 detected, wire 1 missed, wire 2 not a hazard",
               w[0]["detected"] and not w[1]["detected"] and not w[2]["counted"])
    k_cross = next(k for k in range(N) if float(f"{SPEED * k / FPS:.9f}") >= HEAD_X)
    check("wire 0 GT crossing time", w[0]["gt_crossing_time_s"], k_cross / FPS, 1e-5)
    check_true("no notes about contact-time mismatch", not any("differs" in n for n in j["notes"]),
               str(j["notes"]))
    for png in ("topview.png", "alert_timeline.png"):
        path = os.path.join(plots, png)
        check_true(f"{png} written", os.path.isfile(path) and os.path.getsize(path) > 10000)

    # Ground truth with only groundtruth.tum (a real dataset): wire metrics null.
    gt_only = os.path.join(root, "gt_only")
    os.makedirs(gt_only, exist_ok=True)
    with open(os.path.join(gt, "groundtruth.tum")) as src, open(os.path.join(gt_only, "groundtruth.tum"), "w") as dst:
        dst.write(src.read())
    jpath = os.path.join(root, "gt_only.json")
    rc, out, err = run_eval(exe, "--groundtruth", gt_only, "--run", run, "--json", jpath, "--quiet")
    check_true("groundtruth.tum-only folder evaluates", rc == 0, err)
    if rc == 0:
        with open(jpath) as f:
            j2 = json.load(f)
        check_true("wire metrics null without wires.yaml",
                   j2["wire_recall"] is None and j2["false_alerts_per_10min"] is None and j2["hazard_wires"] is None)
        check("trajectory metrics still computed", j2["scale_error_percent"], -50.0, 1e-4)
        check("tracked fraction from GT rate", j2["tracked_fraction"], (N - 30) / N)

    # Body-frame ground truth (EuRoC style) + T_BS: moved to the camera, same scores.
    body = os.path.join(root, "gt_body")
    os.makedirs(body, exist_ok=True)
    yaw = math.radians(90)  # sensor rotated 90 deg about body z, 5 cm lever arm
    R_bs = [[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]
    t_bs = [0.05, -0.02, 0.01]
    with open(os.path.join(body, "sensor.yaml"), "w") as f:
        f.write("%YAML:1.0\nT_BS:\n  cols: 4\n  rows: 4\n  data: [" +
                ", ".join(str(v) for r_, t_ in zip(R_bs, t_bs) for v in (*r_, t_)) + ", 0, 0, 0, 1]\n")
    # T_world_body = T_world_cam * T_BS^-1
    R_sb = [[R_bs[j][i] for j in range(3)] for i in range(3)]
    t_sb = [-sum(R_sb[i][j] * t_bs[j] for j in range(3)) for i in range(3)]
    R_wb = [[sum(R_WORLD_CAM[i][k] * R_sb[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    q_wb = quat_from_rot(R_wb)
    with open(os.path.join(body, "groundtruth_body.tum"), "w") as f:
        for k in range(N):
            t = k / FPS
            p = [SPEED * t + sum(R_WORLD_CAM[0][j] * t_sb[j] for j in range(3)),
                 sum(R_WORLD_CAM[1][j] * t_sb[j] for j in range(3)),
                 CAM_H + sum(R_WORLD_CAM[2][j] * t_sb[j] for j in range(3))]
            f.write(tum_line(t, p, q_wb))
    jpath = os.path.join(root, "gt_body.json")
    rc, out, err = run_eval(exe, "--groundtruth", os.path.join(body, "groundtruth_body.tum"), "--gt-body-to-cam",
                            os.path.join(body, "sensor.yaml"), "--run", run, "--json", jpath, "--quiet")
    check_true("body ground truth + --gt-body-to-cam evaluates", rc == 0, err)
    if rc == 0:
        with open(jpath) as f:
            j3 = json.load(f)
        check("body GT: ate_sim3_rmse_m", j3["ate_sim3_rmse_m"], 0.0, 1e-5)
        check("body GT: scale_error_percent", j3["scale_error_percent"], -50.0, 1e-4)
        check("body GT: gravity_error_deg", j3["gravity_error_deg"], 0.0, 1e-3)
    expect_error(exe, "bad T_BS file", ["--groundtruth", gt, "--run", run, "--gt-body-to-cam",
                                        os.path.join(gt, "wires.yaml")], "T_BS")

    # Bad input: one line on stderr, non-zero exit.
    expect_error(exe, "missing gt folder", ["--groundtruth", os.path.join(root, "nope"), "--run", run], "not found")
    expect_error(exe, "missing run folder", ["--groundtruth", gt, "--run", os.path.join(root, "nope")], "not found")
    expect_error(exe, "no arguments", [], "required")
    expect_error(exe, "unknown flag", ["--bogus"], "unknown argument")
    expect_error(exe, "unknown --set", ["--groundtruth", gt, "--run", run, "--set", "x=1"], "unknown parameter")
    bad = os.path.join(root, "bad_run")
    os.makedirs(bad, exist_ok=True)
    with open(os.path.join(run, "trajectory.tum")) as src, open(os.path.join(bad, "trajectory.tum"), "w") as dst:
        dst.write(src.read())
    with open(os.path.join(bad, "alerts.csv"), "w") as f:
        f.write("t,id,level,distance,bearing,height,time_to_contact,confidence\n1.0,3,2,abc,0,0,0,0\n")
    expect_error(exe, "malformed alerts.csv", ["--groundtruth", gt, "--run", bad], "alerts.csv:2")
    with open(os.path.join(bad, "alerts.csv"), "w") as f:
        f.write("t,id,level,distance,bearing,height,time_to_contact,confidence\n")
    with open(os.path.join(bad, "trajectory.tum"), "w") as f:
        f.write("0.0 1 2 3 0 0 0\n")
    expect_error(exe, "short TUM row", ["--groundtruth", gt, "--run", bad], "trajectory.tum:1")
    bad_gt = os.path.join(root, "bad_gt")
    os.makedirs(bad_gt, exist_ok=True)
    with open(os.path.join(gt, "groundtruth.tum")) as src, open(os.path.join(bad_gt, "groundtruth.tum"), "w") as dst:
        dst.write(src.read())
    with open(os.path.join(bad_gt, "wires.yaml"), "w") as f:
        f.write("wires:\n  - id: 0\n    hazard: true\n    level: knee\n    points: [[0,0,0],[1,0,0]]\n")
    expect_error(exe, "unknown wire level", ["--groundtruth", bad_gt, "--run", run], "unknown level")
    with open(os.path.join(bad_gt, "wires.yaml"), "w") as f:
        f.write("wires: [ {id: 0\n")
    expect_error(exe, "unreadable wires.yaml", ["--groundtruth", bad_gt, "--run", run], "unreadable YAML")
    rc, out, _ = run_eval(exe, "--help")
    check_true("--help exits 0 with usage", rc == 0 and "usage" in out)

    print(f"{len(failures)} failure(s)" + (": " + ", ".join(failures) if failures else ""))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
