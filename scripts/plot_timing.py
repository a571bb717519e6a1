#!/usr/bin/python3
"""Per-stage timing histogram of a run: plot_timing.py RUN_DIR/timing.csv OUT.png"""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_timing.py timing.csv OUT.png")
    with open(sys.argv[1]) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit("plot_timing.py: no rows in " + sys.argv[1])
    stages = [c for c in rows[0].keys() if c.endswith("_ms")]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for s in stages:
        vals = sorted(float(r[s]) for r in rows if r[s] not in ("", "nan"))
        if not vals:
            continue
        med = vals[len(vals) // 2]
        ax.hist(vals, bins=40, histtype="step", linewidth=1.5,
                label="%s (median %.2f ms)" % (s[:-3], med))
    ax.set_xlabel("ms per frame")
    ax.set_ylabel("frames")
    ax.set_title("thin_wire_vo per-stage time, %d frames" % len(rows))
    ax.legend()
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=100)


if __name__ == "__main__":
    main()
