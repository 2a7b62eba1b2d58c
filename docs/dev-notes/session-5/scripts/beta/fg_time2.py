"""us/step and post-processing of one checkout: fixed grasp 0.5 s with the frictional row.
usage: python fg_time2.py CHECKOUT"""
import sys, json
sys.path.insert(0, sys.argv[1])
from nsmb.scenes.fixed_grasp import simulate
simulate(t_final=0.01, contact="kelvin-voigt-coulomb")
res, p = simulate(t_final=0.5, contact="kelvin-voigt-coulomb")
e = res.meta["engine"]
print(json.dumps(dict(co=sys.argv[1], us=round(e["us_per_step"], 1),
      post_ms=round(1e3 * (res.meta["wall_total_s"] - res.loop_wall_s), 1),
      has_steps=res.__dict__.get("contact_steps") is not None)))
