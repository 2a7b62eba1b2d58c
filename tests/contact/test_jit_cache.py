"""numba's cache reuses a caller compiled against an old callee in another file;
``contact.jit_cache.invalidate_stale`` (run when contact / nsmb are imported) prevents it."""

import subprocess
import sys
import textwrap

PROGRAM = textwrap.dedent("""
    import sys
    from pathlib import Path
    sys.path.insert(0, sys.argv[1])
    if sys.argv[2] == "guard":
        from contact.jit_cache import invalidate_stale
        invalidate_stale(Path(sys.argv[1]) / "pkg")
    from pkg.a import f
    print(f(1))
""")


def _make(tmp_path, inc):
    pkg = tmp_path / "pkg"
    pkg.mkdir(parents=True, exist_ok=True)
    (pkg / "__init__.py").touch()
    (pkg / "b.py").write_text(f"from numba import njit\n\n@njit(cache=True)\ndef g(x):\n"
                              f"    return x + {inc}\n")
    if not (pkg / "a.py").exists():  # the caller's file is never touched again
        (pkg / "a.py").write_text("from numba import njit\nfrom pkg.b import g\n\n"
                                  "@njit(cache=True)\ndef f(x):\n    return 2 * g(x)\n")


def _run(tmp_path, mode):
    out = subprocess.run([sys.executable, "-c", PROGRAM, str(tmp_path), mode],
                         capture_output=True, text=True, timeout=300, check=True)
    return int(out.stdout.strip())


def test_numba_alone_runs_a_stale_caller_and_the_guard_recompiles_it(tmp_path):
    _make(tmp_path / "plain", 1)
    _make(tmp_path / "guarded", 1)
    assert _run(tmp_path / "plain", "none") == 4
    assert _run(tmp_path / "guarded", "guard") == 4
    _make(tmp_path / "plain", 100)      # edit the callee only
    _make(tmp_path / "guarded", 100)
    assert _run(tmp_path / "plain", "none") == 4          # numba's own cache: stale (2 * 2)
    assert _run(tmp_path / "guarded", "guard") == 202     # recompiled against the new g
    assert _run(tmp_path / "guarded", "guard") == 202     # and cached again
