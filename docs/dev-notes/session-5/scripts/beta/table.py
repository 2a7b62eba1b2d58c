"""Table of the fixed-grasp summary.json figures over the run directories given."""
import json, sys
keys = ["first_contact_t", "free_squeeze_N", "free_max_df_I", "motion_max_dchi", "motion_max_dphi",
        "contact_max_df_I", "contact_max_dmu_I", "contact_force_1pct_settled_t", "end_h_ext_z",
        "end_dchi", "end_dphi", "end_df_I", "end_dmu_I", "max_newton_euler_residual", "us_per_step"]
ek = ["max_drift_p", "max_drift_R", "mean_iterations", "max_iterations", "unconverged_steps", "tol"]
rows = []
for d in sys.argv[1:]:
    s = json.load(open(d + "/summary.json"))
    rows.append((d.rstrip("/").split("/")[-1], s))
print("| key | " + " | ".join(r[0] for r in rows) + " |")
print("|---" * (len(rows) + 1) + "|")
for k in keys:
    print(f"| {k} | " + " | ".join(f"{r[1].get(k):.4g}" if isinstance(r[1].get(k), float) else str(r[1].get(k)) for r in rows) + " |")
for k in ek:
    print(f"| engine.{k} | " + " | ".join(f"{r[1]['engine'].get(k):.4g}" for r in rows) + " |")
