"""problems/compare_contact_models.py: the grasp with each contact model; the compliant rows
stay stable where the explicit Kelvin–Voigt force does not (h·sqrt(k/m_eff) ≈ 2.8)."""

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("compare_contact_models",
                                               ROOT / "problems" / "compare_contact_models.py")
ccm = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ccm)


def test_compliant_rows_are_stable_where_the_explicit_force_is_not(tmp_path):
    rows = ccm.compare((1e7,), (4e-4,), 0.1)
    by = {r["model"]: r for r in rows}
    rows_kv, force_kv = by["kelvin-voigt-coulomb"], by["kelvin-voigt"]
    assert rows_kv["unsolved"] == 0 and rows_kv["finite"]
    assert rows_kv["max_dev"] < 1e-4            # measured 4.8e-5 (rigid grasp, same h)
    assert force_kv["max_dev"] > 1e-3           # measured 6.5e-3 and growing
    paths = ccm.write_outputs(rows, tmp_path)
    assert all(p.stat().st_size > 0 for p in paths)
    assert json.loads((tmp_path / "contact_models.json").read_text())[0]["k"] == 1e7
