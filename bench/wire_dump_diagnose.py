#!/usr/bin/env python3
# Diagnosis of the wire stage on one synth_walk render: per distance-to-contact bin, how often the
# hazard wire has 2D wire-candidate chains (and what the 3D fit made of them: fit / shape /
# ground / vertical / too few depths, mean points/usable depths/matched, depth error, sigma),
# long non-candidate chains lying on it (2D label misses), a track, a confirmed track, hazard
# geometry, an alert. Needs the TWV_WIRE_DUMP file of the run (see wire_stage.h):
#   TWV_WIRE_DUMP=/tmp/run.dump process_dataset --input RENDER/walk.bag --out /tmp/run
#   bench/wire_dump_diagnose.py RENDER /tmp/run.dump [v]     (v: one line per frame)
# Pure Python 3 + PyYAML; the wire is projected with the ground-truth poses and camera.
import sys, math, yaml, collections
# Start conditions of an alert (T line field 25, wire_stage.cpp hazards()): the frames where the
# wire's track was hazardous but not alerted are counted under each condition it failed.
BLOCKS = [(1, 'unconf'), (2, 'short'), (4, 'along'), (8, 'below'), (16, 'lowconf'),
          (32, 'hits'), (64, 'near'), (128, 'epi'), (256, 'sigma'), (512, 'far'), (1024, 'offview'), (2048, 'dup')]
gt_dir, dump_path = sys.argv[1], sys.argv[2]
verbose = len(sys.argv) > 3
sc = yaml.safe_load(open(gt_dir + '/scene.yaml'))
W, H = sc['camera']['width'], sc['camera']['height']
fx = 0.5 * W / math.tan(0.5 * math.radians(sc['camera']['hfov_deg']))
cx, cy = 0.5 * (W - 1), 0.5 * (H - 1)
speed = sc['walk']['speed_mps']
wires = [w for w in yaml.safe_load(open(gt_dir + '/wires.yaml'))['wires'] if w.get('hazard')]
gt = {}
for l in open(gt_dir + '/groundtruth.tum'):
    if l.startswith('#'): continue
    v = list(map(float, l.split()))
    gt[round(v[0], 4)] = v[1:]
def rot(q):
    x, y, z, w = q
    return [[1-2*(y*y+z*z), 2*(x*y-z*w), 2*(x*z+y*w)],
            [2*(x*y+z*w), 1-2*(x*x+z*z), 2*(y*z-x*w)],
            [2*(x*z-y*w), 2*(y*z+x*w), 1-2*(x*x+y*y)]]
def proj(pose, p):
    t = pose[:3]; R = rot(pose[3:])
    d = [p[i]-t[i] for i in range(3)]
    c = [sum(R[i][j]*d[i] for i in range(3)) for j in range(3)]
    if c[2] < 0.3: return None
    return (fx*c[0]/c[2]+cx, fx*c[1]/c[2]+cy, c[2])
def segdist(q, poly):
    best = 1e9; bz = None
    for (a, b) in zip(poly, poly[1:]):
        dx, dy = b[0]-a[0], b[1]-a[1]; l2 = dx*dx+dy*dy
        u = 0 if l2 == 0 else max(0, min(1, ((q[0]-a[0])*dx+(q[1]-a[1])*dy)/l2))
        px, py = a[0]+u*dx, a[1]+u*dy
        d = math.hypot(q[0]-px, q[1]-py)
        if d < best: best = d; bz = a[2]+u*(b[2]-a[2])
    return best, bz
frames = []
cur = None
for l in open(dump_path):
    f = l.split()
    if not f: continue
    if f[0] == 'F':
        cur = {'t': float(f[1]), 'C': [], 'N': [], 'T': []}; frames.append(cur)
    elif f[0] == 'C' and len(f) > 8: cur['C'].append(f[1:])
    elif f[0] == 'N': cur['N'].append(f[1:])
    elif f[0] == 'T': cur['T'].append(f[1:])
NCR = {1: 'short', 2: 'curved', 3: 'thick'}  # N line field 9: why the 2D label rejected it
ST = {0: 'fit', 1: 'shape', 2: 'ground', 3: 'vert', 4: 'fewdepth', 5: '?'}
for wi, w in enumerate(wires):
    tc = w['contact_time_s']
    print(f"=== wire {w['id']} diam {w['diameter_m']*1000:.1f} mm level {w['level']} contact {tc:.2f}")
    bins = collections.OrderedDict((b, collections.Counter()) for b in [(0,2),(2,3),(3,4),(4,5),(5,6),(6,8),(8,12)])
    for fr in frames:
        t = fr['t']; pose = gt.get(round(t, 4))
        if pose is None or t > tc: continue
        d = (tc - t) * speed
        b = next((b for b in bins if b[0] <= d < b[1]), None)
        if b is None: continue
        poly = [proj(pose, p) for p in w['points']]
        poly = [p for p in poly if p and -50 < p[0] < W+50 and -50 < p[1] < H+50]
        if len(poly) < 2: continue
        C = bins[b]; C['frames'] += 1
        on = set(); stat = []
        for c in fr['C']:
            pts = [(float(c[7+2*k]), float(c[8+2*k])) for k in range(6)]
            ds = sorted(segdist(q, poly) for q in pts)
            if ds[3][0] < 4.0:
                on.add(c[0]); st = int(c[1])
                C['cand'] += 1; C['st_'+ST[st]] += 1
                C['npts'] += int(c[2]); C['nsamp'] += int(c[3]); C['nmatch'] += int(c[4])
                zgt = ds[3][1]; rho = float(c[5])
                if rho > 0: C['rhoerr_n'] += 1; C['rhoerr'] += (1.0/rho)/zgt - 1; C['relsig'] += float(c[6])
                stat.append(ST[st] + f"({c[2]}/{c[3]}/{c[4]} z{1/rho if rho>0 else 0:.1f}/{zgt:.1f} s{float(c[6]):.2f})")
        if on: C['f_cand'] += 1
        nmiss = 0
        for n in fr['N']:
            pts = [(float(n[2+2*k]), float(n[3+2*k])) for k in range(3)]
            ds = sorted(segdist(q, poly)[0] for q in pts)
            if ds[1] < 4.0:
                nmiss += 1
                if len(n) > 8: C['nc_' + NCR.get(int(n[8]), '?')] += 1
        if nmiss: C['f_noncand'] += 1
        tr = [x for x in fr['T'] if x[23] in on]
        if tr: C['f_track'] += 1
        if any(x[1] == '1' for x in tr): C['f_conf'] += 1
        if any(x[8] == '1' for x in tr):
            C['f_hazard'] += 1
            # Told distance of the hazardous track(s) against the GT distance to contact.
            dt = [float(x[9]) for x in tr if x[8] == '1' and x[9] != 'nan']
            if dt and d > 0.3: C['derr'] += sorted(dt)[len(dt) // 2] / d - 1; C['derr_n'] += 1
        if any(x[13] == '1' for x in tr): C['f_alert'] += 1
        elif any(x[8] == '1' for x in tr) and len(tr[0]) > 25:
            # Hazardous but not alerted: which start condition failed (any of its tracks).
            blk = 0
            for x in tr:
                if x[8] == '1': blk |= int(x[25])
            for bit, name in BLOCKS:
                if blk & bit: C['b_' + name] += 1
        if verbose:
            print(f"t {t:.2f} d {d:.2f} cand {stat} noncand {nmiss} tracks " +
                  ' '.join(f"[id{x[0]} c{x[1]} o{x[2]} h{x[3]} tri{x[4]} iso{x[5]} L{x[6]} r{x[7]} hz{x[8]} d{x[9]} h{x[10]} lv{x[11]} rs{x[12]} A{x[13]} ah{x[24]}]" for x in tr))
    print("bin     frames f_cand f_noncand f_track f_conf f_hazard f_alert | cand fit shape ground vert fewdepth | npts nsamp nmatch zerr relsig | hazard, no alert: " + ' '.join(n for _, n in BLOCKS) + " | noncand chains: short curved thick | derr")
    for b, C in bins.items():
        n = max(1, C['cand']); ne = max(1, C['rhoerr_n'])
        print(f"{b[0]:>2}-{b[1]:<3} {C['frames']:6d} {C['f_cand']:6d} {C['f_noncand']:9d} {C['f_track']:7d} {C['f_conf']:6d} {C['f_hazard']:8d} {C['f_alert']:7d} | {C['cand']:4d} {C['st_fit']:3d} {C['st_shape']:5d} {C['st_ground']:6d} {C['st_vert']:4d} {C['st_fewdepth']:8d} | {C['npts']/n:5.0f} {C['nsamp']/n:5.0f} {C['nmatch']/n:6.0f} {C['rhoerr']/ne:+.2f} {C['relsig']/ne:.2f} | " + ' '.join(f"{C['b_' + n]:{len(n)}d}" for _, n in BLOCKS) + f" | {C['nc_short']:5d} {C['nc_curved']:6d} {C['nc_thick']:5d} | {C['derr']/max(1,C['derr_n']):+.2f}")
