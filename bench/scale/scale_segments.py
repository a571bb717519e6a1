#!/usr/bin/env python3
# Diagnostic for the metric scale (issue 5): needs numpy (Debian python3-numpy, /usr/bin/python3).
# usage: scale_segments.py SUITE_OUT [SUITE_CACHE]: Sim(3) scale error of the published trajectory
# over all frames, after the IMU scale became valid, and from 5 s after that.
import sys, csv, os, numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tum_io import tum
def sim3(E,G):
    me,mg=E.mean(0),G.mean(0); e=E-me; g=G-mg
    C=g.T@e/len(E); U,S,Wt=np.linalg.svd(C); D=np.eye(3); D[2,2]=np.sign(np.linalg.det(U@Wt))
    s=np.trace(np.diag(S)@D)/((e**2).sum()/len(E)); return s
import json
suite=sys.argv[1]; cache=sys.argv[2] if len(sys.argv) > 2 else 'build/suite_cache'
skey=json.load(open(suite+'/suite.json')).get('synth_key','')
tot=[[],[],[]]
for n in sorted(os.listdir(suite+'/runs')):
    key=[k for k in os.listdir(cache) if k.startswith(n+'_ffull_'+skey)][0]
    gt=tum(f'{cache}/{key}/groundtruth.tum'); es=tum(f'{suite}/runs/{n}/trajectory.tum')
    rows={round(float(r['stamp']),4):r for r in csv.DictReader(open(f'{suite}/runs/{n}/timing.csv'))}
    ks=sorted(k for k in es if k in gt and k in rows)
    tv=next((k for k in ks if rows[k]['scale_source']=='2'),None)
    out=[]
    for t0 in [ks[0], tv, (tv+5 if tv else None)]:
        if t0 is None: out.append(float('nan')); continue
        kk=[k for k in ks if k>=t0]
        E=np.array([es[k] for k in kk]); G=np.array([gt[k] for k in kk])
        out.append(100*(1/sim3(E,G)-1))
    for i in range(3): tot[i].append(abs(out[i]))
    print(f"{n:22s} valid_at {tv-ks[0] if tv else -1:5.1f}s  all {out[0]:+6.1f}  after_valid {out[1]:+6.1f}  after_valid+5 {out[2]:+6.1f}")
print("mean |.|", [round(np.nanmean(x),1) for x in tot])
