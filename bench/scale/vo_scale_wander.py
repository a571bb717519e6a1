#!/usr/bin/env python3
# Diagnostic for the VO's scale drift (issues 4, 5), against the ground truth rather than the
# IMU estimate that follows it: per walk, the true visual scale s(t) (m per visual unit) is the
# GT displacement over 1 s divided by the visual-unit displacement (odom increments / the scale
# in use, timing.csv); from 5 s on, "wander" = median |log s(t) - log s(t - 5 s)| and "slope" =
# least-squares d log s / dt per 10 s (> 0: the map shrinks, a visual unit grows in metres).
# Needs numpy (/usr/bin/python3 on Debian).
# usage: vo_scale_wander.py SUITE_OUT [RENDER_CACHE] [-v]   (RENDER_CACHE: bench/suite.sh's
#        TWV_SUITE_CACHE, default build/suite_cache; -v: one line per walk)
import csv, glob, os, sys
import numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tum_io import tum

args = [a for a in sys.argv[1:] if a != '-v']
verbose = '-v' in sys.argv
suite = args[0]
cache = args[1] if len(args) > 1 else 'build/suite_cache'
wander_all, slope_all = [], []
for d in sorted(glob.glob(os.path.join(suite, 'runs', '*'))):
    run = os.path.basename(d)
    renders = glob.glob(os.path.join(cache, run + '_f*'))
    if not renders:
        continue
    gt = tum(os.path.join(renders[0], 'groundtruth.tum'))
    es = tum(os.path.join(d, 'trajectory.tum'))
    rows = {round(float(r['stamp']), 4): r for r in csv.DictReader(open(os.path.join(d, 'timing.csv')))}
    ks = sorted(k for k in es if k in gt and k in rows)
    if len(ks) < 300:
        continue
    vis = [np.zeros(3)]
    for a, b in zip(ks[:-1], ks[1:]):
        s = float(rows[b]['scale'])
        vis.append(vis[-1] + (es[b] - es[a]) / (s if s > 0 and np.isfinite(s) else 1.0))
    vis = np.array(vis)
    G = np.array([gt[k] for k in ks])
    T = np.array(ks) - ks[0]
    W = 30  # frames (1 s at 30 Hz)
    ls, ts = [], []
    for i in range(W, len(ks)):
        dg, dv = np.linalg.norm(G[i] - G[i - W]), np.linalg.norm(vis[i] - vis[i - W])
        if T[i] < 5.0 or dg < 0.3 or dv <= 0.0:
            continue  # standing, or before 5 s
        ls.append(np.log(dg / dv))
        ts.append(T[i])
    if len(ls) < 200:
        continue
    ls, ts = np.array(ls), np.array(ts)
    lag = 150  # samples of 1/30 s: 5 s
    wander = float(np.median(np.abs(ls[lag:] - ls[:-lag])))
    slope = float(np.polyfit(ts, ls, 1)[0] * 10.0)
    wander_all.append(wander)
    slope_all.append(slope)
    if verbose:
        print('%-22s wander(5 s) %.3f  slope %+.3f per 10 s' % (run, wander, slope))
if wander_all:
    print('%s: %d walks, mean wander(5 s) %.3f, mean |slope| %.3f, signed %+.3f per 10 s' % (
        suite, len(wander_all), np.mean(wander_all), np.mean(np.abs(slope_all)), np.mean(slope_all)))
