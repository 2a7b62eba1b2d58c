"""``import contact`` works without nsmb (the numerics library never imports the engine)."""

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_import_contact_does_not_import_nsmb():
    code = (
        "import sys, contact, contact.kernels, contact.convex, contact.fixtures.handmade;"
        "bad = [m for m in sys.modules if m == 'nsmb' or m.startswith('nsmb.')];"
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)


def test_no_source_file_in_contact_mentions_an_nsmb_import():
    for path in (ROOT / "contact").rglob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                assert all(not a.name.split(".")[0] == "nsmb" for a in node.names), path
            elif isinstance(node, ast.ImportFrom):
                assert (node.module or "").split(".")[0] != "nsmb", path
