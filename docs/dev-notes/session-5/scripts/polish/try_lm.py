import sys, glob, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from proto_lm import lm
from instr import polish_log
from contact import ContactProblem
from contact import kernels as K
files = sorted(glob.glob('/work/notes/s5/polish/fails/*.npz')) + sorted(glob.glob('contact/fixtures/spatial_tripod_k1e5_step*.npz'))
nu0 = float(sys.argv[1]) if len(sys.argv) > 1 else 1e-3
for f in files:
    p = ContactProblem.load(f); G, c, mu = map(np.array, (p.G, p.c, p.mu)); nb = p.n_bilateral; m = p.size
    df = K._diag_floor(G, m); lam = np.zeros(m); out = []
    for it in range(1, 3201):
        K._sweep_spatial(G, c, mu, nb, lam, 1.0, df)
        if it in (50, 200, 800, 3200):
            ok, x, nf = lm(G, c, mu, nb, lam, 1e-9, steps=30, nu0=nu0)
            ok2 = polish_log(G, c, mu, nb, lam, 1e-9)[0]
            out.append(f"{it}:{'LM' if ok else '--'}{nf:2d}/{'N' if ok2 else '-'}")
    print(f.split('/')[-1][:28].ljust(28), m, ' '.join(out))
