"""Drift extrapolation (session 4's proto3.drift_jump) then the session-4 polish, on the creep cases."""
import sys, numpy as np
sys.path.insert(0, '/work/notes/s4/tripod'); sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from proto3 import drift_jump
from instr import polish_log
from contact import ContactProblem
from contact import kernels as K
for f in sys.argv[1:]:
    p = ContactProblem.load(f); G, c, mu = map(np.array, (p.G, p.c, p.mu)); nb = p.n_bilateral; m = p.size; nc = len(mu)
    df = K._diag_floor(G, m); out = []
    for start in (800, 3200):
        lam = np.zeros(m)
        for it in range(start): K._sweep_spatial(G, c, mu, nb, lam, 1.0, df)
        s = f'{start}:'
        x = lam.copy(); tot = 0
        for j in range(6):
            snap = x.copy()
            for _ in range(50): K._sweep_spatial(G, c, mu, nb, x, 1.0, df)
            sj = drift_jump(G, c, mu, nb, x, snap, nc, 3); tot += sj
            for _ in range(10): K._sweep_spatial(G, c, mu, nb, x, 1.0, df)
            r = K.natural_map_residual_spatial(G, c, mu, nb, x, np.empty(m))
            ok = polish_log(G, c, mu, nb, x, 1e-9)[0]
            s += f' j{j}(s={sj:.0f},r={r:.0e},{"OK" if ok else "-"})'
            if ok: break
        out.append(s)
    print(f.split('/')[-1], m, ' | '.join(out))
