import sys, time, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from boxgrid import box_grid
from contact import ContactProblem, solve
a = np.load(sys.argv[1])
for n, kk, seed, st, it, t in a[a[:, 3] != 0]:
    n, seed = int(n), int(seed)
    G, c, mu = box_grid(n, 1000 * n + seed, k=None if kk == 0 else 1e5)
    p = ContactProblem.spatial(G, c, mu)
    p.save(f'/work/notes/s5/polish/fails/box{n}_{"k" if kk else "r"}_{seed}.npz')
    s = solve(p, 'prox', max_iter=200_000)
    r = solve(p, 'clarabel-desaxce')
    print(n, 'k' if kk else 'rigid', seed, f'prox2e5 {s.status} {s.iterations} {s.residual:.1e} | cdx {r.status} {r.residual:.1e} {r.iterations} {r.wall_time:.2f}s | dxi {np.abs(r.velocity-s.velocity).max():.1e}')
