"""Output directories of ``nsmb run`` / ``nsmb sweep``: validated early, written atomically.

A result file is never written in place. :func:`atomic_path` yields a temporary name in the
target's directory and moves the finished file over the target with :func:`os.replace`, so a
reader sees the old file or the new one, never a truncated one. A run directory is handled by
:class:`RunDir`:

1. :meth:`RunDir.open` validates the directory before any simulation starts: it is created if
   missing, must be a directory, must be writable, and must be either empty or a directory an
   earlier ``nsmb`` command wrote (it holds ``manifest.json``); anything else is refused, so
   files of unknown origin are never mixed with a new run.
2. Every file of the run is written into a staging directory inside it
   (:meth:`RunDir.staging`); an error or an interrupt while writing removes the staging
   directory and leaves the earlier run untouched.
3. :meth:`RunDir.commit` moves the staged files into place (renames only), writes
   ``manifest.json`` last and deletes the files the earlier manifest lists that this run did
   not rewrite, so the directory holds exactly one run.

``manifest.json`` (format ``nsmb-manifest/1``)::

    {"format": "nsmb-manifest/1", "command": "run", "problem": "bouncing-ball",
     "files": {"trajectory.npz": 123456, "stats.json": 812, ...},   # relative path: bytes
     "complete": true, "stopped_early": null, "flagged_steps": 0, "exit_status": 0}
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

MANIFEST = "manifest.json"
FORMAT = "nsmb-manifest/1"
_STAGING_PREFIX = ".nsmb-staging-"
_TMP_PREFIX = ".nsmb-tmp-"


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: permissions of a new result file (``mkstemp`` creates 0600; results are ordinary files)
_FILE_MODE = 0o666 & ~_umask()


class OutputError(ValueError):
    """An output path that cannot hold the results (named in the message)."""


# ---------------------------------------------------------------------------- single files
@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success move it over ``path``.

    The temporary file is in the same directory (same file system, so :func:`os.replace` is
    atomic) and is removed if the block raises (disk full, interrupt, ...).

    Raises
    ------
    OutputError
        The parent directory of ``path`` does not exist or is not a directory.
    """
    path = Path(path)
    parent = path.parent
    if not parent.is_dir():
        raise OutputError(f"cannot write {path}: directory {parent} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=_TMP_PREFIX, suffix=path.suffix, dir=parent)
    os.close(fd)
    os.chmod(tmp, _FILE_MODE)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def strict_json(obj: Any) -> Any:
    """``obj`` with every non-finite float (NaN, ±inf) replaced by ``None``, recursively.

    ``json.dumps`` writes NaN/inf as ``NaN``/``Infinity``, which is not JSON; results record
    "not measured / not finite" as ``null`` instead.
    """
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, Mapping):
        return {k: strict_json(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [strict_json(v) for v in obj]
    if hasattr(obj, "tolist") and hasattr(obj, "dtype"):  # numpy scalars and arrays
        return strict_json(obj.tolist())
    return obj


def write_json(path: str | Path, obj: Any, *, indent: int | None = 1, **kw: Any) -> Path:
    """Write ``obj`` as strict JSON (:func:`strict_json`, ``allow_nan=False``) atomically."""
    return write_text(path, json.dumps(strict_json(obj), indent=indent, allow_nan=False, **kw))


# ---------------------------------------------------------------------------- directories
def read_manifest(path: str | Path) -> dict[str, Any] | None:
    """The manifest of directory ``path`` or ``None`` when it has none.

    Raises
    ------
    OutputError
        ``manifest.json`` exists but is not a manifest (corrupt or foreign).
    """
    p = Path(path) / MANIFEST
    if not p.is_file():
        return None
    try:
        m = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise OutputError(f"{p} is not a readable nsmb manifest ({exc})") from None
    if not isinstance(m, dict) or m.get("format") != FORMAT or not isinstance(m.get("files"),
                                                                            dict):
        raise OutputError(f"{p} is not an nsmb manifest (format {FORMAT!r} expected)")
    return m


def _files_under(root: Path) -> dict[str, int]:
    out = {}
    for dirpath, _dirs, files in os.walk(root):
        for f in files:
            full = Path(dirpath) / f
            out[full.relative_to(root).as_posix()] = full.stat().st_size
    return dict(sorted(out.items()))


class RunDir:
    """An output directory validated for one run (module docstring)."""

    def __init__(self, path: Path, old: dict[str, Any] | None,
                 created: tuple[Path, ...] = ()) -> None:
        self.path = path
        self.old = old
        #: the directories :meth:`open` created, outermost first (removed by :meth:`discard`)
        self.created = created

    @classmethod
    def open(cls, path: str | Path, *, option: str = "--out") -> RunDir:
        """Validate ``path`` (create it if missing); see the module docstring.

        Raises
        ------
        OutputError
            ``path`` is a file, cannot be created or written, or holds files that no
            ``nsmb`` command wrote (no ``manifest.json``); the message names it.
        """
        p = Path(path)
        if p.exists() and not p.is_dir():
            raise OutputError(f"{option} {path}: is a file, not a directory")
        missing = [d for d in (p, *p.parents) if not d.exists()][::-1]
        try:
            p.mkdir(parents=True, exist_ok=True)
            fd, probe = tempfile.mkstemp(prefix=_TMP_PREFIX, dir=p)
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            raise OutputError(f"{option} {path}: cannot write there "
                              f"({exc.strerror or exc})") from None
        for stale in p.glob(_STAGING_PREFIX + "*"):  # left by a killed run
            shutil.rmtree(stale, ignore_errors=True)
        for stale in p.glob(_TMP_PREFIX + "*"):
            with contextlib.suppress(OSError):
                stale.unlink()
        old = read_manifest(p)
        if old is None:
            foreign = sorted(e.name for e in p.iterdir())
            if foreign:
                shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
                raise OutputError(
                    f"{option} {path}: directory is not empty and has no {MANIFEST} (not "
                    f"written by nsmb): {shown}; give a new or empty directory or one an "
                    f"earlier nsmb run wrote")
        return cls(p, old, tuple(missing))

    def discard(self) -> None:
        """Undo :meth:`open` for a command that ends before writing anything (interrupted
        before its first step): remove the directories it created, if still empty."""
        for d in reversed(self.created):
            with contextlib.suppress(OSError):
                d.rmdir()
        self.created = ()

    @contextlib.contextmanager
    def staging(self) -> Iterator[Path]:
        """A fresh directory inside the run directory to write every file of the run into;
        removed when the block raises (or after :meth:`commit` emptied it)."""
        stage = Path(tempfile.mkdtemp(prefix=_STAGING_PREFIX, dir=self.path))
        try:
            yield stage
        finally:
            shutil.rmtree(stage, ignore_errors=True)

    def commit(self, stage: Path, info: Mapping[str, Any],
               in_place: tuple[str, ...] = ()) -> dict[str, Any]:
        """Move the staged files into place, write the manifest, remove stale files.

        Parameters
        ----------
        stage : Path
            The directory of :meth:`staging`.
        info : mapping
            Manifest entries besides ``format`` and ``files`` (``command``, ``problem``,
            ``complete``, ``stopped_early``, ``flagged_steps``, ``exit_status``).
        in_place : tuple of str
            Files this command wrote directly into the directory (see :meth:`begin`), listed
            too.

        Returns
        -------
        dict
            The manifest written.
        """
        files = _files_under(stage)
        if MANIFEST in files:
            raise OutputError(f"a run may not write its own {MANIFEST}")
        for rel in files:
            dst = self.path / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            if dst.is_dir():
                shutil.rmtree(dst)
            os.replace(stage / rel, dst)
        for rel in in_place:
            if rel not in files and (self.path / rel).is_file():
                files[rel] = (self.path / rel).stat().st_size
        manifest = {"format": FORMAT, **info, "files": dict(sorted(files.items()))}
        write_json(self.path / MANIFEST, manifest)
        self._remove_stale(set(files))
        self.old = manifest
        return manifest

    def begin(self, info: Mapping[str, Any], files: list[str]) -> None:
        """Record, before a long command writes ``files`` in place (a sweep's row log), a
        manifest with ``complete = false`` that lists them with the earlier run's files, so
        an interrupted command leaves a directory a rerun accepts and :meth:`commit` cleans."""
        old = dict(self.old["files"]) if self.old else {}
        for rel in files:
            p = self.path / rel
            old[rel] = p.stat().st_size if p.is_file() else 0
        manifest = {"format": FORMAT, **info, "complete": False, "files": old}
        write_json(self.path / MANIFEST, manifest)
        self.old = manifest

    def add(self, rel: str) -> None:
        """Record a file written into the directory after :meth:`commit` (e.g. a replay)."""
        m = read_manifest(self.path)
        if m is None:
            raise OutputError(f"{self.path} has no {MANIFEST} to add {rel!r} to")
        m["files"][rel] = (self.path / rel).stat().st_size
        write_json(self.path / MANIFEST, m)

    def _remove_stale(self, keep: set[str]) -> None:
        if self.old is None:
            return
        for rel in self.old.get("files", {}):
            if rel in keep or rel == MANIFEST:
                continue
            p = self.path / rel
            if p.resolve().is_relative_to(self.path.resolve()) and p.is_file():
                p.unlink()
                with contextlib.suppress(OSError):  # drop emptied sub-directories
                    for parent in p.relative_to(self.path).parents:
                        if str(parent) != ".":
                            (self.path / parent).rmdir()


def record_in_manifest(run_dir: str | Path, path: str | Path) -> None:
    """If ``path`` lies inside ``run_dir`` and that directory has a manifest, list it there
    (so a later run into the directory removes it with the rest)."""
    run_dir, path = Path(run_dir).resolve(), Path(path).resolve()
    if not path.is_relative_to(run_dir) or read_manifest(run_dir) is None:
        return
    RunDir(run_dir, None).add(path.relative_to(run_dir).as_posix())
