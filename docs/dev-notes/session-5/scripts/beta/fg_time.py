"""Fixed grasp us/step, beta = 1 and 1/2 alternating in one process (0.3 s runs, warm).
usage: python fg_time.py CHECKOUT [repeats]"""
import sys
sys.path.insert(0, sys.argv[1])
from nsmb.scenes.fixed_grasp import simulate
n = int(sys.argv[2]) if len(sys.argv) > 2 else 4
simulate(t_final=0.01, bilateral_beta=1.0)
out = {1.0: [], 0.5: []}
for _ in range(n):
    for b in (1.0, 0.5):
        res, _p = simulate(t_final=0.3, bilateral_beta=b)
        e = res.meta["engine"]
        out[b].append((round(e["us_per_step"], 1), round(e["mean_iterations"], 1)))
for b, v in out.items():
    print(f"beta={b}: us/step, mean sweeps per run: {v}")
