import sys; sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from gen import problems
from contact import solve
n = int(sys.argv[1]); seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0
for full, idx, p in problems(n, seed):
    s = solve(p, 'prox')
    if not s.success:
        tag = f"{'full' if full else 'rd'}_s{seed}_{idx:04d}"
        p.save(f"/work/notes/s5/polish/fails/{tag}.npz")
        print(tag, p.size, len(p.mu), p.n_bilateral, s.status, s.iterations, f"{s.residual:.2e}")
