"""Keep numba's on-disk cache consistent with the sources it was compiled from.

numba's ``cache=True`` keys a cached function by the modification stamp of *its own* file
only: a compiled caller is reused after an edit of a callee in another file, silently running
the old callee (measured with numba 0.68: ``f`` calling ``b.g``; after editing ``g``,
``f`` still returns the old result until its cache is removed). nsmb's kernels call across
files (the engine loop calls :mod:`contact.kernels`), so after a ``git pull`` or an edit a
developer could run stale machine code.

:func:`invalidate_stale` hashes the sources compiled code can depend on
(:func:`kernel_sources`: every file that mentions numba, and the modules those files take
upper-case constants from, which numba freezes into the machine code); when the hash
differs from the one recorded beside the cache, it removes that package's cached machine
code (``*.nbi``, ``*.nbc``) so everything recompiles once. An edit of any other file (the
command line, a study's figures, a controller written in Python) keeps the cache: those
files hold no compiled code and no value compiled code reads. Cost: a few ms at import.
``NSMB_JIT_CACHE_CHECK=0`` turns it off.
"""

from __future__ import annotations

import hashlib
import os
import re
from collections.abc import Iterable
from pathlib import Path

_STAMP = ".jit_source_hash"


def source_hash(dirs: Iterable[Path], files: Iterable[Path] | None = None) -> str:
    """SHA-1 over the relative paths and bytes of every ``*.py`` under ``dirs`` (or of
    ``files``, which lie under ``dirs``)."""
    dirs = [Path(d) for d in dirs]
    chosen = None if files is None else {Path(f) for f in files}
    h = hashlib.sha1()
    for d in dirs:
        for p in sorted(d.rglob("*.py")):
            if chosen is None or p in chosen:
                h.update(str(p.relative_to(d.parent)).encode())
                h.update(p.read_bytes())
    return h.hexdigest()


# ``from a.b import (X, y)`` anywhere (also indented: a kernel factory's imports; in a
# docstring it only adds a file), the names up to the closing parenthesis or the end of the
# line; ``import a.b [as c]`` (its attributes). Unanchored, so the search skips to "from "
# and "import " at C speed.
_FROM_IMPORT = re.compile(rb"from ([A-Za-z_][\w.]*) import (\([^)]*\)|[^\n]*)")
_IMPORT = re.compile(rb"import ([A-Za-z_][\w.]*)")
_CONSTANT = re.compile(rb"\b_*[A-Z][A-Z0-9_]*\b")


def kernel_sources(dirs: Iterable[Path]) -> list[Path]:
    """The ``*.py`` files under ``dirs`` whose edit can change compiled code.

    A file that mentions ``numba`` may define kernels (or kernel factories); a module such a
    file imports an upper-case name from (``from nsmb.model import CONE_SLACK``) or imports
    whole (``import nsmb.engine.options as o``) may hold a constant that numba freezes into
    the caller's machine code, and so on transitively.
    Every other file is plain Python at run time: kernels cannot call it.
    """
    dirs = [Path(d) for d in dirs]
    by_module: dict[str, Path] = {}
    text: dict[Path, bytes] = {}
    for d in dirs:
        for p in d.rglob("*.py"):
            parts = p.relative_to(d.parent).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            by_module[".".join(parts)] = p
            text[p] = p.read_bytes()
    chosen = {p for p, b in text.items() if b"numba" in b}
    todo = list(chosen)
    while todo:
        src = text[todo.pop()]
        deps = [m.group(1) for m in _FROM_IMPORT.finditer(src) if _CONSTANT.search(m.group(2))]
        deps += [m.group(1) for m in _IMPORT.finditer(src)]
        for name in deps:
            dep = by_module.get(name.decode())
            if dep is not None and dep not in chosen:
                chosen.add(dep)
                todo.append(dep)
    return sorted(chosen)


def invalidate_stale(package_dir: Path, depends_on: Iterable[Path] = ()) -> bool:
    """Remove ``package_dir``'s numba cache if any source it may have compiled changed
    (:func:`kernel_sources` of ``package_dir`` and ``depends_on``).

    Parameters
    ----------
    package_dir : Path
        The package whose ``__pycache__`` directories hold the cache.
    depends_on : iterable of Path
        Other package directories whose kernels ``package_dir``'s kernels call.

    Returns
    -------
    bool
        True if a stale cache was removed. Read-only installs are left alone.
    """
    if os.environ.get("NSMB_JIT_CACHE_CHECK", "1") == "0":
        return False
    package_dir = Path(package_dir)
    dirs = [package_dir, *map(Path, depends_on)]
    digest = source_hash(dirs, kernel_sources(dirs))
    stamp = package_dir / "__pycache__" / _STAMP
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    removed = False
    try:
        for pattern in ("*.nbi", "*.nbc"):
            for f in package_dir.rglob(f"__pycache__/{pattern}"):
                f.unlink(missing_ok=True)
                removed = True
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # read-only install: its cache was built from these very sources
        return removed
    return removed
