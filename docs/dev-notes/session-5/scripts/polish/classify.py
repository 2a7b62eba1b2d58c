"""Classify the saved failures: long prox, clarabel-desaxce, rank, long Newton."""
import sys, glob, numpy as np
sys.path.insert(0, '.')
from contact import ContactProblem, solve
from contact.kernels import natural_map_residual_spatial
for f in sorted(glob.glob('/work/notes/s5/polish/fails/*.npz')):
    p = ContactProblem.load(f)
    G = np.array(p.G); w = np.linalg.eigvalsh(G)
    rank = int((w > 1e-10 * w.max()).sum())
    s1 = solve(p, 'prox')
    s2 = solve(p, 'prox', max_iter=1_000_000)
    r = solve(p, 'clarabel-desaxce', tol=1e-9)
    r11 = solve(p, 'clarabel-desaxce', tol=1e-11)
    dv = np.abs(s2.velocity - r.velocity).max()
    print(f.split('/')[-1], f"m={p.size} nc={len(p.mu)} nb={p.n_bilateral} rank={rank} | prox1e4 {s1.residual:.1e} | prox1e6 {s2.status} {s2.iterations} {s2.residual:.1e} | cdx {r.status} {r.residual:.1e} it{r.iterations} | cdx11 {r11.status} {r11.residual:.1e} | dxi(prox1e6,cdx) {dv:.1e}")
