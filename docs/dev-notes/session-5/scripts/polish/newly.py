import sys, time, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from gen import problems
from contact import solve
R = '/work/notes/s5/polish/runs'
for seed in range(6):
    a = np.load(f'{R}/base_s{seed}.npz', allow_pickle=True)['rec']; b = np.load(f'{R}/v1_s{seed}.npz', allow_pickle=True)['rec']
    idx = set(np.where((a[:, 1] != 0) & (b[:, 1] == 0))[0])
    for j, (full, i, p) in enumerate(problems(2000, seed)):
        if j in idx:
            s = solve(p, 'prox'); r = solve(p, 'clarabel-desaxce'); l = solve(p, 'prox', max_iter=10**6)
            tag = f"{'full' if full else 'rd'}_s{seed}_{i:04d}"
            print(tag, p.size, len(p.mu), p.n_bilateral, f'base 10000 sweeps -> v1 {s.iterations} {s.status} {s.residual:.0e} {s.wall_time*1e3:.2f}ms | cdx {r.status} {r.residual:.0e} | long prox {l.iterations} | dxi(v1,cdx) {np.abs(s.velocity-r.velocity).max():.1e} dxi(v1,long) {np.abs(s.velocity-l.velocity).max():.1e}')
            if r.success: p.save(f'/work/notes/s5/polish/newly/{tag}.npz')
