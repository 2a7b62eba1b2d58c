import sys, numpy as np
sys.path.insert(0, '.')
from contact import ContactProblem, solve
seed = int(sys.argv[1]); A = np.load(f'/work/notes/s5/polish/runs/p_v1_s{seed}.npz', allow_pickle=True)['rec']
bad = set(np.where(A[:, 1] != 0)[0])
rng = np.random.default_rng(seed); j = 0
for full in (True, False):
    for idx in range(3000):
        n_c, n_b = int(rng.integers(1, 17)), int(rng.integers(0, 3))
        m = n_b + 2 * n_c
        n_dof = m + int(rng.integers(0, 4)) if full else max(1, m - int(rng.integers(1, m)))
        W = rng.normal(size=(n_dof, m)); G = W.T @ np.diag(rng.uniform(0.2, 5.0, n_dof)) @ W
        p = ContactProblem.planar(0.5 * (G + G.T), W.T @ rng.normal(size=n_dof), rng.uniform(0, 1.5, n_c), n_bilateral=n_b)
        if j in bad:
            tag = f"{'full' if full else 'rankdef'}_s{seed}_{idx:04d}"
            p.save(f'/work/notes/s5/polish/pfails/{tag}.npz')
            s = solve(p, 'prox'); l = solve(p, 'lemke'); c = solve(p, 'clarabel-desaxce')
            w = np.linalg.eigvalsh(np.array(p.G)); rank = int((w > 1e-10 * w.max()).sum())
            print(tag, f'm={m} nb={n_b} rank={rank} | v2 prox {s.status} {s.iterations} {s.residual:.0e} | lemke {l.status} {l.residual:.0e} dxi {np.abs(s.velocity - l.velocity).max():.0e} | cdx {c.status} {c.residual:.0e} dxi {np.abs(s.velocity - c.velocity).max():.0e}')
        j += 1
