#!/usr/bin/python3
"""Per-stage timing histogram of a run: plot_timing.py RUN_DIR/timing.csv OUT.png

The x axis spans up to the 99th percentile of the total (rare outliers, e.g. a map
bootstrap, would otherwise squash every bar to the left); frames beyond it are counted in
the title, with the maximum. Medians and 95th percentiles per stage are in the legend."""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def pct(vals, q):
    return vals[min(len(vals) - 1, int(q * (len(vals) - 1) + 0.5))]


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_timing.py timing.csv OUT.png")
    with open(sys.argv[1]) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit("plot_timing.py: no rows in " + sys.argv[1])
    stages = [c for c in rows[0].keys() if c.endswith("_ms") and c != "read_ms"]
    series = {}
    for s in stages:
        vals = sorted(float(r[s]) for r in rows if r[s] not in ("", "nan"))
        if vals:
            series[s] = vals
    if not series:
        sys.exit("plot_timing.py: no *_ms columns in " + sys.argv[1])
    ref = series.get("total_ms", max(series.values(), key=lambda v: v[-1]))
    x_max = max(1e-3, 1.2 * pct(ref, 0.99))
    beyond = sum(1 for v in ref if v > x_max)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    bins = [x_max * i / 60 for i in range(61)]
    for s, vals in series.items():
        ax.hist([min(v, x_max) for v in vals], bins=bins, histtype="step", linewidth=1.5,
                label="%s (median %.2f, p95 %.2f ms)" % (s[:-3], pct(vals, 0.5), pct(vals, 0.95)))
    ax.set_xlim(0, x_max)
    ax.set_xlabel("ms per frame (values beyond the axis are drawn in the last bin)")
    ax.set_ylabel("frames")
    title = "thin_wire_vo per-stage time, %d frames" % len(rows)
    if beyond:
        title += "; %d total beyond %.1f ms (max %.1f ms)" % (beyond, x_max, ref[-1])
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=100)


if __name__ == "__main__":
    main()
