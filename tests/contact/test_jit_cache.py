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


def _make_with_constant(root, inc, note):
    """``a.f`` calls ``b.g``, which adds ``c.INC`` (a constant numba freezes into ``g``);
    ``plain.py`` holds no kernel and no constant a kernel reads."""
    pkg = root / "pkg"
    pkg.mkdir(parents=True, exist_ok=True)
    (pkg / "__init__.py").touch()
    (pkg / "c.py").write_text(f"INC = {inc}\n")
    (pkg / "plain.py").write_text(f"def describe():\n    return {note!r}\n")
    if not (pkg / "a.py").exists():
        (pkg / "b.py").write_text("from numba import njit\nfrom pkg.c import INC\n\n"
                                  "@njit(cache=True)\ndef g(x):\n    return x + INC\n")
        (pkg / "a.py").write_text("from numba import njit\nfrom pkg.b import g\n\n"
                                  "@njit(cache=True)\ndef f(x):\n    return 2 * g(x)\n")


def _cache_files(root):
    """Name and modification time of each cache file (a recompile rewrites them)."""
    return sorted((p.name, p.stat().st_mtime_ns)
                  for p in (root / "pkg").rglob("__pycache__/*.nb[ic]"))


def test_only_edits_compiled_code_can_see_drop_the_cache(tmp_path):
    from contact.jit_cache import kernel_sources

    _make_with_constant(tmp_path, 1, "first")
    assert _run(tmp_path, "guard") == 4
    cached = _cache_files(tmp_path)
    assert cached  # f and g were written to the cache
    assert [p.name for p in kernel_sources([tmp_path / "pkg"])] == ["a.py", "b.py", "c.py"]
    _make_with_constant(tmp_path, 1, "second")   # an edit of plain Python only
    assert _run(tmp_path, "guard") == 4
    assert _cache_files(tmp_path) == cached       # kept: nothing compiled can see the edit
    _make_with_constant(tmp_path, 100, "second")  # the constant g freezes
    assert _run(tmp_path, "guard") == 202         # dropped and recompiled
