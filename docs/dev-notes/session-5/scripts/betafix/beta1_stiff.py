"""Attribution check: the stiff contact-model rows with bilateral_beta=1 on the current code.
Usage: python beta1_stiff.py CHECKOUT"""
import sys
sys.path.insert(0, sys.argv[1])
sys.path.insert(0, sys.argv[1] + "/problems")
from fixed_grasp_contact_models import MODELS, _run  # noqa: E402

for s_env in (1e7, 1e8):
    for label, over in MODELS:
        res, s = _run(4e-4, s_env, 1.0, dict(over, bilateral_beta=1.0))
        print(f"{s_env:g} {label}: {s['status']} end {abs(s['end_h_ext_z']):.4f} "
              f"dfI {s.get('contact_max_df_I'):.3g} sweeps {s['engine']['mean_iterations']:.0f}",
              flush=True)
