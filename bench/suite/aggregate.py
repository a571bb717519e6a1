#!/usr/bin/python3
"""Collects OUT/runs/<scene>_s<seed>/{status,eval.json} of bench/suite.sh into one table
(stdout, OUT/suite.md) and OUT/suite.json, with the aggregate over the suite.

usage: aggregate.py --out OUT [--mode M] [--imu yes|no] [--frames F] [--synth-key K]
                    [--wall-s S] NAME...        (NAME = <scene>_s<seed>)
Exit status 1 if any run failed."""
import argparse
import json
import math
import os
import statistics
import sys

# (json key, column title, format)
COLUMNS = [
    ("frames", "frames", "{:d}"),
    ("tracked_fraction", "tracked", "{:.3f}"),
    ("ate_sim3_percent", "ATE%", "{:.2f}"),
    ("scale_error_percent", "scale%", "{:+.1f}"),
    ("scale_error_walking_percent", "wscale%", "{:.1f}"),
    ("ate_se3_percent", "SE3%", "{:.2f}"),
    ("rpe_1s_trans_percent", "RPE%", "{:.2f}"),
    ("rpe_1s_rot_deg", "RPEdeg", "{:.2f}"),
    ("gravity_error_deg", "grav_deg", "{:.2f}"),
    ("camera_height_error_median_m", "camh_m", "{:.3f}"),
    ("hazard_wires", "hazard", "{:d}"),
    ("wire_recall", "recall", "{:.2f}"),
    ("wire_recall_2s", "recall2s", "{:.2f}"),
    ("mean_lead_time_s", "lead_s", "{:.2f}"),
    ("false_alert_events", "FA_ev", "{:d}"),
    ("false_alerts_per_10min", "FA/10min", "{:.2f}"),
    ("distance_error_median_percent", "dist%", "{:.1f}"),
    ("level_accuracy", "level", "{:.2f}"),
    ("fps_median", "fps", "{:.1f}"),
]
# Metrics averaged over runs (mean and median of the runs that have a value).
AVERAGED = ["tracked_fraction", "ate_sim3_percent", "ate_sim3_rmse_m", "ate_se3_rmse_m",
            "ate_se3_percent", "camera_height_error_median_m", "camera_height_valid_fraction",
            "scale_error_percent", "scale_error_walking_percent", "rpe_1s_trans_percent",
            "rpe_1s_rot_deg", "gravity_error_deg", "mean_lead_time_s",
            "distance_error_median_percent", "level_accuracy", "fps_median"]
LEAD_REQUIRED_S = 2.0  # evaluate's default wire/recall_lead_s


def fmt(v, f):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if "d" in f:
        return f.format(int(v))
    return f.format(v)


def diameter_class(d):
    if d is None:
        return "unknown"
    if d < 0.0015:
        return "<1.5mm"
    if d <= 0.0055:
        return "1.5-5.5mm"
    return ">5.5mm"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--mode", default="process_dataset")
    ap.add_argument("--imu", default="yes")
    ap.add_argument("--frames", default="full")
    ap.add_argument("--synth-key", default="")
    ap.add_argument("--wall-s", type=float, default=float("nan"))
    ap.add_argument("names", nargs="*")
    a = ap.parse_args()

    runs = []
    for name in a.names:
        d = os.path.join(a.out, "runs", name)
        scene, _, seed = name.rpartition("_s")
        r = {"name": name, "scene": scene, "seed": int(seed) if seed.isdigit() else seed}
        try:
            with open(os.path.join(d, "status")) as f:
                status = f.read().strip()
        except OSError:
            status = "FAIL no status (job did not finish)"
        r["status"] = "OK" if status == "OK" else "FAIL"
        if status != "OK":
            r["reason"] = status[5:] if status.startswith("FAIL ") else status
        else:
            try:
                with open(os.path.join(d, "eval.json")) as f:
                    r["eval"] = json.load(f)
            except (OSError, ValueError) as e:
                r["status"], r["reason"] = "FAIL", f"eval.json unreadable: {e}"
        runs.append(r)

    ok = [r for r in runs if r["status"] == "OK"]
    agg = {"runs": len(runs), "ok": len(ok), "failed": len(runs) - len(ok)}
    for k in AVERAGED:
        vals = [r["eval"].get(k) for r in ok]
        vals = [v for v in vals if isinstance(v, (int, float)) and math.isfinite(v)]
        if k == "scale_error_percent":  # average the magnitude, the sign cancels otherwise
            vals = [abs(v) for v in vals]
            k = "abs_scale_error_percent"
        agg[k] = {"mean": statistics.fmean(vals) if vals else None,
                  "median": statistics.median(vals) if vals else None, "n": len(vals)}
    # Pooled over the suite: wires, false-alert events over the total duration.
    haz = det = det2 = events = 0
    dur = 0.0
    by_diam = {}
    for r in ok:
        e = r["eval"]
        if e.get("hazard_wires") is None:
            continue
        haz += e["hazard_wires"]
        det += e.get("hazard_detected", 0)
        det2 += e.get("hazard_detected_2s", 0)
        events += e["false_alert_events"]
        dur += e["duration_s"] or 0.0
        for w in e.get("wires", []):
            if not w.get("counted"):
                continue
            c = by_diam.setdefault(diameter_class(w.get("diameter_m")), {"wires": 0, "detected_2s": 0})
            c["wires"] += 1
            lead = w.get("lead_time_s")
            c["detected_2s"] += int(lead is not None and lead >= LEAD_REQUIRED_S)
    for c in by_diam.values():
        c["recall_2s"] = c["detected_2s"] / c["wires"] if c["wires"] else None
    agg.update({
        "hazard_wires": haz, "hazard_detected": det, "hazard_detected_2s": det2,
        "wire_recall": det / haz if haz else None, "wire_recall_2s": det2 / haz if haz else None,
        "recall_2s_by_diameter": dict(sorted(by_diam.items())),
        "false_alert_events": events, "duration_s": dur,
        "false_alerts_per_10min": events / dur * 600.0 if dur > 0 else None,
    })

    # Table.
    head = ["run", "status"] + [c[1] for c in COLUMNS]
    rows = []
    for r in runs:
        if r["status"] == "OK":
            rows.append([r["name"], "OK"] + [fmt(r["eval"].get(k), f) for k, _, f in COLUMNS])
        else:
            rows.append([r["name"], "FAIL"] + ["-"] * len(COLUMNS))

    def agg_row(label, stat):
        cells = [label, ""]
        for k, _, f in COLUMNS:
            key = "abs_scale_error_percent" if k == "scale_error_percent" else k
            if key in AVERAGED or key == "abs_scale_error_percent":
                v = agg.get(key, {}).get(stat)
                cells.append(fmt(v, f.replace("+", "")))
            elif k == "hazard_wires" and stat == "mean":
                cells.append(str(haz))
            elif k in ("wire_recall", "wire_recall_2s", "false_alerts_per_10min") and stat == "mean":
                cells.append(fmt(agg[k], f))
            elif k == "false_alert_events" and stat == "mean":
                cells.append(str(events))
            else:
                cells.append("")
        return cells

    rows.append(agg_row("MEAN / pooled", "mean"))
    rows.append(agg_row("MEDIAN", "median"))
    widths = [max(len(str(x[i])) for x in [head] + rows) for i in range(len(head))]
    lines = ["  ".join(str(c).rjust(w) if i > 1 else str(c).ljust(w) for i, (c, w) in enumerate(zip(row, widths)))
             for row in [head] + rows]
    lines.insert(1, "-" * len(lines[0]))
    lines.insert(len(lines) - 2, "-" * len(lines[0]))
    meta = (f"mode {a.mode}, IMU {a.imu}, frames {a.frames}, synth {a.synth_key}, "
            f"{agg['ok']}/{agg['runs']} runs OK, wall {a.wall_s:.0f} s")
    notes = ["MEAN row: mean over runs, except hazard/recall/recall2s/FA_ev/FA/10min which are pooled "
             "over the suite (FA/10min = total events / total duration x 600); scale% is |scale error|.",
             "recall_2s by wire diameter (pooled): " +
             (", ".join(f"{k} {fmt(v['recall_2s'], '{:.2f}')} ({v['detected_2s']}/{v['wires']})"
                        for k, v in agg["recall_2s_by_diameter"].items()) or "no hazard wires")]
    for r in runs:
        if r["status"] != "OK":
            notes.append(f"FAIL {r['name']}: {r.get('reason', '')}")
    text = "\n".join(["Suite: " + meta] + lines + notes) + "\n"
    print(text, end="")

    with open(os.path.join(a.out, "suite.md"), "w") as f:
        f.write(f"# Benchmark suite\n\n{meta}\n\n")
        f.write("| " + " | ".join(head) + " |\n|" + "|".join("---" for _ in head) + "|\n")
        for row in rows:
            f.write("| " + " | ".join(str(c) for c in row) + " |\n")
        f.write("\n" + "\n".join("- " + n for n in notes) + "\n")
    with open(os.path.join(a.out, "suite.json"), "w") as f:
        json.dump({"meta": {"mode": a.mode, "imu": a.imu, "frames": a.frames, "synth_key": a.synth_key,
                            "wall_s": a.wall_s},
                   "aggregate": agg,
                   "runs": [{k: v for k, v in r.items() if k != "eval"} |
                            ({"metrics": {k: r["eval"].get(k) for k, _, _ in COLUMNS}} if "eval" in r else {})
                            for r in runs]},
                  f, indent=2)
    return 0 if agg["failed"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
