import sys, glob, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from instr import prox
from contact import ContactProblem
from contact.kernels import prox_spatial
for f in sorted(glob.glob('/work/notes/s5/polish/fails/*.npz')):
    p = ContactProblem.load(f); G, c, mu = map(np.array, (p.G, p.c, p.mu))
    print(f.split('/')[-1], p.size)
    it, st, lam, ev = prox(G, c, mu, p.n_bilateral)
    l2 = np.zeros(p.size); it2, st2 = prox_spatial(G, c, mu, p.n_bilateral, l2, np.empty(p.size), 1e-9, 10000)
    print('  instr', it, st, 'kernel', it2, st2, 'same lam', np.array_equal(lam, l2))
