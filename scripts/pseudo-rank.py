#!/usr/bin/env python3
# docs/results-profiles.md, "Pseudo ground truth": over the rows of a scripts/envelope.sh folder
# (rep 1 of each), the rank correlation of each row's ATE against the default row's trajectory
# (the pseudo reference of `dse --reference auto`) with its ATE against motion capture.
#   scripts/pseudo-rank.py OUT_DIR [SLAMADAPT_BINARY]   (default build/release/runtime/slamadapt)
import json, subprocess, sys, statistics
out = sys.argv[1]
S = sys.argv[2] if len(sys.argv) > 2 else 'build/release/runtime/slamadapt'
ref = f'{out}/row0-rep1/trajectory.txt'
rows = {}
for line in open(f'{out}/rows.txt'):
    i, name, kind, d = line.rstrip('\n').split('|')
    if not d.endswith('rep1') or i == '0': continue
    j = json.load(open(d + '/summary.json'))
    mocap = j['accuracy']['ate_rmse_m']
    r = subprocess.run([S, 'eval', '--gt', ref, '--est', d + '/trajectory.txt', '--json'], capture_output=True, text=True)
    pseudo = json.loads(r.stdout)['ate']['translation_m']['rmse'] if r.returncode == 0 else None
    rows[name] = (mocap, pseudo)
def ranks(v):
    order = sorted(range(len(v)), key=lambda k: v[k]); r = [0]*len(v)
    for pos, k in enumerate(order): r[k] = pos
    return r
names = [n for n in rows if rows[n][1] is not None]
m = [rows[n][0] for n in names]; p = [rows[n][1] for n in names]
rm, rp = ranks(m), ranks(p); n = len(names)
rho = 1 - 6 * sum((a - b) ** 2 for a, b in zip(rm, rp)) / (n * (n * n - 1))
conc = disc = 0
for a in range(n):
    for b in range(a + 1, n):
        s = (m[a] - m[b]) * (p[a] - p[b]); conc += s > 0; disc += s < 0
print(f'{out}: {n} configurations against the default at every frame: Spearman rho {rho:.3f}, Kendall tau {(conc - disc) / (n * (n - 1) / 2):.3f}')
for k in sorted(range(n), key=lambda k: m[k]):
    print(f'| {names[k]} | {m[k]:.4f} | {p[k]:.4f} |')
