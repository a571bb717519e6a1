#!/usr/bin/env python3
# Diagnostic for the metric scale (issue 5): needs numpy (Debian python3-numpy, /usr/bin/python3).
# Ideal-IMU check: triplet accelerations of the GT vs of the visual trajectory (odom increments /
# running scale), both in the GT world frame after a Umeyama rotation fit.
# usage: SPANS="5 9" WIN=4 STEP=2 ideal_imu_scale.py GT.tum RUN_DIR: least-squares scale of the
# visual triplet accelerations against the ground truth's (a perfect IMU), per window, all axes,
# vertical, horizontal and along the optical axis; "imu" = the estimator's scale at the window end.
import sys, csv, os, numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tum_io import tum
def tumq(p):
    return tum(p, slice(4, 8))
def Rq(q):
    x,y,z,w=q; return np.array([[1-2*(y*y+z*z),2*(x*y-z*w),2*(x*z+y*w)],[2*(x*y+z*w),1-2*(x*x+z*z),2*(y*z-x*w)],[2*(x*z-y*w),2*(y*z+x*w),1-2*(x*x+y*y)]])
gq=tumq(sys.argv[1])
gt=tum(sys.argv[1]); es=tum(sys.argv[2]+'/trajectory.tum')
rows={round(float(r['stamp']),4):r for r in csv.DictReader(open(sys.argv[2]+'/timing.csv'))}
ks=sorted(k for k in es if k in gt and k in rows)
vis=[np.zeros(3)]
for a,b in zip(ks[:-1],ks[1:]):
    s=float(rows[b]['scale']); s = s if s>0 and np.isfinite(s) else 1.0
    vis.append(vis[-1]+(es[b]-es[a])/s)
V=np.array(vis); G=np.array([gt[k] for k in ks]); T=np.array(ks)
# yaw-only fit (both frames are z up)
mv,mg=V.mean(0),G.mean(0); e=V-mv; g=G-mg
ang=np.arctan2((e[:,0]*g[:,1]-e[:,1]*g[:,0]).sum(),(e[:,0]*g[:,0]+e[:,1]*g[:,1]).sum())
R=np.array([[np.cos(ang),-np.sin(ang),0],[np.sin(ang),np.cos(ang),0],[0,0,1]])
V=(R@V.T).T
W0=float(os.environ.get("WIN","3")); step=float(os.environ.get("STEP","1"))
for span in [int(x) for x in os.environ.get("SPANS","5 9 18").split()]:
  print("span",span,"frames")
  idx=range(2*span,len(T))
  AV=[];AG=[];TT=[];FW=[]
  for k in idx:
    j=k-span;i=j-span
    av=((V[k]-V[j])/(T[k]-T[j])-(V[j]-V[i])/(T[j]-T[i]))/(0.5*(T[k]-T[i]))
    ag=((G[k]-G[j])/(T[k]-T[j])-(G[j]-G[i])/(T[j]-T[i]))/(0.5*(T[k]-T[i]))
    AV.append(av);AG.append(ag);TT.append(T[k]-T[0]);FW.append(Rq(gq[ks[j]])[:,2])
  AV=np.array(AV);AG=np.array(AG);TT=np.array(TT);FW=np.array(FW)
  t=W0
  while t<=TT[-1]:
    m=(TT>t-W0)&(TT<=t)
    if m.sum()>10:
      av=AV[m];ag=AG[m];fw=FW[m]; afv=(av*fw).sum(1); afg=(ag*fw).sum(1); sf=(afg*afg).sum()/(afg*afv).sum()
      s_gv=(ag*av).sum()/(av*av).sum()   # ag = s av (vis regressor)
      s_vg=(ag*ag).sum()/(ag*av).sum()   # av = ag/s (vis dependent)
      sz=(ag[:,2]*ag[:,2]).sum()/(ag[:,2]*av[:,2]).sum()
      sh=(ag[:,:2]*ag[:,:2]).sum()/(ag[:,:2]*av[:,:2]).sum()
      r=rows[ks[np.searchsorted(T-T[0],t)]] if t<T[-1]-T[0] else rows[ks[-1]]
      print(f"{t:5.1f} s_vreg {s_gv:6.3f} s_vdep {s_vg:6.3f} z {sz:6.3f} h {sh:6.3f} fwd {sf:6.3f} rmsGf {np.sqrt((afg**2).mean()):4.2f} rmsG {np.sqrt((ag**2).mean()):5.2f} imu {r['scale_imu'][:6]}")
    t+=step
