import sys, numpy as np
A = np.load(sys.argv[1], allow_pickle=True); B = np.load(sys.argv[2], allow_pickle=True)
a, b = A['rec'], B['rec']
for full in (1.0, 0.0):
    s = a[:, 0] == full
    newly_fail = int(((a[s, 1] == 0) & (b[s, 1] != 0)).sum()); newly_ok = int(((a[s, 1] != 0) & (b[s, 1] == 0)).sum())
    fewer = int((b[s, 2] < a[s, 2]).sum()); more = int((b[s, 2] > a[s, 2]).sum()); same = int((b[s, 2] == a[s, 2]).sum())
    ident = sum(np.array_equal(x, y) for x, y in zip(A['X'][s], B['X'][s]))
    print('full' if full else 'rankdef', 'A fails', int((a[s,1]!=0).sum()), 'B fails', int((b[s,1]!=0).sum()), 'newly failing', newly_fail, 'newly solved', newly_ok, 'fewer/same/more sweeps', fewer, same, more, 'bit-identical lam,xi', ident, 'sweeps A/B', int(a[s,2].sum()), int(b[s,2].sum()), 'wall A/B %.3f %.3f' % (a[s,3].sum(), b[s,3].sum()))
