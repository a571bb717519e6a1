#!/usr/bin/env python3
# Map-scale wander from process_dataset --oracle-motion's oracle.csv (issues 4, 5): the tracked
# |t| against the map, over the ground truth's |t| in the map's first units (log_t_ratio), is
# the map's scale as tracking sees it, plus tracking noise. Per walk: its 1 s running median
# m(t), "wander" = median |m(t) - m(t - 5 s)| and "slope" = least-squares dm/dt per 10 s.
# With --oracle-part none nothing is replaced (the closed loop); with length/direction/rotation
# the ground truth replaces that part of the motion mapping gets, which shows what drives the
# map's scale. Needs numpy (/usr/bin/python3 on Debian).
# usage: oracle_map_wander.py OUT_DIR...   (process_dataset output folders with oracle.csv)
import os, sys
import numpy as np

wander, slope = [], []
for d in sys.argv[1:]:
    f = os.path.join(d, 'oracle.csv')
    if not os.path.exists(f):
        print('%s: no oracle.csv' % d, file=sys.stderr)
        continue
    a = np.loadtxt(f, delimiter=',', skiprows=1, ndmin=2)
    if len(a) < 300:
        print('%s: only %d frames, skipped' % (d, len(a)), file=sys.stderr)
        continue
    t, lr = a[:, 0], a[:, 1]
    m = np.array([np.median(lr[max(0, i - 15):i + 15]) for i in range(len(lr))])
    lag = 150  # frames of 1/30 s: 5 s
    wander.append(float(np.median(np.abs(m[lag:] - m[:-lag]))))
    slope.append(float(np.polyfit(t, m, 1)[0] * 10.0))
    print('  %-40s map wander(5 s) %.3f  slope %+.3f per 10 s  per-frame sd %.3f' % (
        os.path.basename(os.path.normpath(d)), wander[-1], slope[-1], lr.std()))
if wander:
    print('%d walks: mean map wander(5 s) %.3f, mean slope %+.3f per 10 s' % (
        len(wander), np.mean(wander), np.mean(slope)))
