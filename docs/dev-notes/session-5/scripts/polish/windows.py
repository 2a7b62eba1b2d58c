import sys, glob, numpy as np
sys.path.insert(0, '.')
from contact import ContactProblem
from contact import kernels as K
for f in sorted(glob.glob('/work/notes/s5/polish/fails/*.npz')):
    p = ContactProblem.load(f); G, c, mu = map(np.array, (p.G, p.c, p.mu)); nb = p.n_bilateral; m = p.size
    dfloor = K._diag_floor(G, m); lam = np.zeros(m); xi = lam.copy()
    alpha, grow, grow_from, peak = 1.0, 0, np.inf, 0.0
    prev, wmax, pwmax, wcount = np.inf, 0.0, np.inf, 0; snap_ok = True
    rows = []; ratios = []; snap0 = lam.copy(); nres = 0
    for it in range(1, 10001):
        delta = K._sweep_spatial(G, c, mu, nb, lam, alpha, dfloor)
        if wcount + 1 == 50:
            w = max(wmax, delta); ratios.append(w / pwmax if pwmax < np.inf else np.nan)
            disp = np.abs(lam - snap0).max(); snap0 = lam.copy()
            r = K.natural_map_residual_spatial(G, c, mu, nb, lam, np.empty(m))
            rows.append((it, alpha, w, ratios[-1], disp / (50 * w), r))
        if delta < 1e-9: nres += 1
        (alpha, grow, grow_from, peak, prev, wmax, pwmax, wcount, snap_ok, action) = K._relax_control(
            delta, alpha, grow, grow_from, peak, prev, wmax, pwmax, wcount, lam, xi, snap_ok, 1e-9)
        if action: print('  action', action, it, alpha)
    R = np.array(ratios[1:])
    print(f.split('/')[-1], 'window ratio min/med/max %.4f %.4f %.4f' % (np.nanmin(R), np.nanmedian(R), np.nanmax(R)), '#>=0.99:', int((R >= 0.99).sum()), 'final alpha', alpha, 'sweeps with delta<tol', nres)
    for r in rows[::40] + rows[-1:]:
        print('   it %5d a=%.4g wmax=%.2e ratio=%.4f coher=%.2f res=%.2e' % r)
