#!/usr/bin/env python3
# Diagnostic for issue 6: what each false-alert event of a suite run is about. For the middle
# row of every event (eval.json false_events), the GT crossing distance of every wire of the
# walk (as in docs/metrics.md, from the GT camera and walking direction) is compared with the
# told distance; the event is put in one of: "after contact" (the nearest hazard wire is
# already passed: an alert that outlived the contact), "distance off" (a hazard wire ahead,
# told more than max(1 m, 30 %) off), "non-hazard <level>" (an overhead/low/side wire is
# nearest), "nothing" (no wire within 3 m of the told distance).
# Needs numpy and PyYAML (/usr/bin/python3 on Debian).
# usage: false_alert_kinds.py SUITE_OUT [RENDER_CACHE]   (default build/suite_cache)
import csv, glob, json, os, sys
import numpy as np
import yaml


def crossing(gt, t, poly):
    """Signed along-track distance from the GT camera at t to wire poly (None: no crossing)."""
    i = min(max(np.searchsorted(gt[:, 0], t), 1), len(gt) - 2)
    j0 = np.searchsorted(gt[:, 0], t - 0.5)
    j1 = min(np.searchsorted(gt[:, 0], t + 0.5), len(gt) - 1)
    c = gt[i, 1:3]
    v = gt[j1, 1:3] - gt[j0, 1:3]
    if np.linalg.norm(v) < 1e-3:
        return None
    u = v / np.linalg.norm(v)
    w = np.array([-u[1], u[0]])
    best = None
    P = np.array(poly)[:, :2]
    for a, b in zip(P[:-1], P[1:]):
        la, lb = (a - c) @ w, (b - c) @ w
        if la * lb <= 0 and la != lb:
            s = (a + la / (la - lb) * (b - a) - c) @ u
            if best is None or abs(s) < abs(best):
                best = s
    return best


suite = sys.argv[1]
cache = sys.argv[2] if len(sys.argv) > 2 else 'build/suite_cache'
kinds = {}
for d in sorted(glob.glob(os.path.join(suite, 'runs', '*'))):
    run = os.path.basename(d)
    renders = glob.glob(os.path.join(cache, run + '_f*'))
    ev = json.load(open(os.path.join(d, 'eval.json'))).get('false_events') or []
    if not renders or not ev:
        continue
    gt = np.loadtxt(os.path.join(renders[0], 'groundtruth.tum'))
    wires = yaml.safe_load(open(os.path.join(renders[0], 'wires.yaml')))['wires']
    rows = list(csv.DictReader(open(os.path.join(d, 'alerts.csv'))))
    for e in ev:
        sel = [r for r in rows if e['t_start'] - 1e-6 <= float(r['t']) <= e['t_end'] + 1e-6
               and int(r['id']) in e['ids']]
        if not sel:
            continue
        r = sel[len(sel) // 2]
        t, told = float(r['t']), float(r['distance'])
        best = None
        for w in wires:
            g = crossing(gt, t, w['points'])
            if g is not None and g > -1.5 and (best is None or abs(g - told) < best[0]):
                best = (abs(g - told), w, g)
        if best is None or best[0] > 3.0:
            kind = 'nothing'
        elif not best[1]['hazard']:
            kind = 'non-hazard ' + best[1]['level']
        elif best[2] < 0.0 or (best[1].get('contact_time_s') or 1e9) + 0.5 < t:
            kind = 'after contact'
        else:
            kind = 'distance off'
        kinds[kind] = kinds.get(kind, 0) + 1
        near = ('wire %d (%s, %.1f mm) GT %.2f m' % (best[1]['id'], best[1]['level'],
                                                   best[1]['diameter_m'] * 1e3, best[2])
                if best else '-')
        print('%-22s t %7.2f s %4.1f s %3d rows  told %.2f m at %.2f m | %-13s %s' % (
            run, e['t_start'], e['t_end'] - e['t_start'], len(sel), told, float(r['height']),
            kind, near))
print('events by kind: ' + ', '.join('%s %d' % kv for kv in sorted(kinds.items())))
