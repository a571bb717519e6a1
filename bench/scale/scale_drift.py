#!/usr/bin/env python3
# Diagnostic for the metric scale (issues 4, 5): how fast the VO's own scale drifts while
# walking, read off the IMU scale estimate that follows it (timing.csv column scale_imu, m per
# visual unit). Per walk: log(scale_imu at the end / scale_imu 3 s after it became valid),
# per 10 s; a positive value means the VO's map (visual units per metre) grew smaller.
# Prints each walk and the mean |drift| and the signed mean (a systematic drift).
# usage: scale_drift.py SUITE_OUT   (e.g. build/suite after bench/suite.sh --seeds "1 2")
import csv, glob, math, os, sys

res = []
for d in sorted(glob.glob(os.path.join(sys.argv[1], 'runs', '*'))):
    rows = list(csv.DictReader(open(os.path.join(d, 'timing.csv'))))
    pts = [(float(r['stamp']), float(r['scale_imu'])) for r in rows
           if r['scale_imu'] not in ('', 'nan')]
    if len(pts) < 10:
        continue
    a = [p for p in pts if p[0] >= pts[0][0] + 3.0]
    if len(a) < 10:
        continue
    res.append((os.path.basename(d), math.log(a[-1][1] / a[0][1]) / (a[-1][0] - a[0][0]) * 10))
for name, r in res:
    print('%-22s %+.3f' % (name, r))
if res:
    print('drift per 10 s: mean |drift| %.3f, signed mean %+.3f (%d walks)' % (
        sum(abs(r) for _, r in res) / len(res), sum(r for _, r in res) / len(res), len(res)))
