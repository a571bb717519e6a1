#!/usr/bin/env python3
# Diagnostic for the metric scale (issue 5): needs numpy (Debian python3-numpy, /usr/bin/python3).
# usage: W=60 visual_scale_windows.py GT.tum RUN_DIR: reconstructs the visual-unit trajectory
# (odom increments / the running scale) and prints the true visual scale (m per visual unit,
# against the GT) over windows of W frames vs the scale in use and the IMU scale.
import sys, csv, os, numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tum_io import tum
gt=tum(sys.argv[1]); es=tum(sys.argv[2]+'/trajectory.tum')
rows={round(float(r['stamp']),4):r for r in csv.DictReader(open(sys.argv[2]+'/timing.csv'))}
ks=sorted(k for k in es if k in gt and k in rows)
W=int(os.environ.get("W","30"))
vis=[np.zeros(3)]
for a,b in zip(ks[:-1],ks[1:]):
    s=float(rows[b]['scale']); s = s if s>0 and np.isfinite(s) else 1.0
    vis.append(vis[-1]+(es[b]-es[a])/s)
vis=np.array(vis); G=np.array([gt[k] for k in ks])
t0=ks[0]
print("  t   true_s(win)  true_s(cum) s_used src  s_imu  s_h")
for i in range(W,len(ks),W):
    dg=np.linalg.norm(G[i]-G[i-W]); dv=np.linalg.norm(vis[i]-vis[i-W])
    cg=np.linalg.norm(G[i]-G[0]); cv=np.linalg.norm(vis[i]-vis[0])
    r=rows[ks[i]]
    print(f"{ks[i]-t0:5.1f} {dg/max(dv,1e-9):8.3f} {cg/max(cv,1e-9):8.3f}  {float(r['scale']):.3f} {r['scale_source']:>6} {r['scale_imu'][:6]:>6} {r['scale_height'][:6]:>6}")
