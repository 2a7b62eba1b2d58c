"""Keep numba's on-disk cache consistent with the sources it was compiled from.

numba's ``cache=True`` keys a cached function by the modification stamp of *its own* file
only: a compiled caller is reused after an edit of a callee in another file, silently running
the old callee (measured with numba 0.68: ``f`` calling ``b.g``; after editing ``g``,
``f`` still returns the old result until its cache is removed). nsmb's kernels call across
files (the engine loop calls :mod:`contact.kernels`), so after a ``git pull`` or an edit a
developer could run stale machine code.

:func:`invalidate_stale` hashes the sources of a package and of the packages it depends on;
when the hash differs from the one recorded beside the cache, it removes that package's
cached machine code (``*.nbi``, ``*.nbc``) so everything recompiles once. Cost: a few ms at
import. ``NSMB_JIT_CACHE_CHECK=0`` turns it off.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from pathlib import Path

_STAMP = ".jit_source_hash"


def source_hash(dirs: Iterable[Path]) -> str:
    """SHA-1 over the relative paths and bytes of every ``*.py`` under ``dirs``."""
    h = hashlib.sha1()
    for d in dirs:
        d = Path(d)
        for p in sorted(d.rglob("*.py")):
            h.update(str(p.relative_to(d.parent)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def invalidate_stale(package_dir: Path, depends_on: Iterable[Path] = ()) -> bool:
    """Remove ``package_dir``'s numba cache if any source it may have compiled changed.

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
    digest = source_hash([package_dir, *depends_on])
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
