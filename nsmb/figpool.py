"""Figures drawn in forked worker processes, so ``nsmb run`` writes them on a second core.

Drawing the figures of a run costs more than simulating it: ``nsmb run nonfixed-grasp``
spends about 0.4 s importing matplotlib and about 1 s laying out and encoding its four
figures (15 axes), against about 1 s for numba's start-up and the compiled loop together.
:func:`started` forks one *zygote* process when the run begins; while the parent imports the
scene and simulates, the zygote imports matplotlib and draws one small warm-up figure (fonts,
the mathtext parser, the PNG encoder). When the run asks for its figures
(:func:`save_figures`), the zygote receives the jobs, forks once per further worker and each
process draws its share, so the figures cost the parent only the wait for the slowest share.

The figures are the same bytes as when drawn in process (same functions, same data, same
matplotlib; ``tests/test_figpool.py`` compares them). A job that fails in a worker, or a
worker that dies, is drawn again in the parent, where the error surfaces as it would without
workers. The pool is used on Linux with at least two usable cores of which one is idle when
the run starts (:func:`idle_cores`); elsewhere, with one core or a busy machine (where the
workers could only take turns with the simulation and add their own start-up), or with the
environment variable ``NSMB_FIGURE_WORKERS=0``, every figure is drawn in process.
``NSMB_FIGURE_WORKERS=N`` sets the number of drawing processes (default: 2, or the usable
cores if fewer) and uses them whatever the load.

The workers live in their own process group: Ctrl-C on the terminal reaches only the parent,
which on any exit from :func:`started` kills the group (by the zygote's id) and reaps the
zygote.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: default number of drawing processes (the zygote and its forks)
DEFAULT_WORKERS = 2
#: the problems of ``nsmb run`` whose run directory holds figures without ``--plots``
FIGURE_PROBLEMS = frozenset({"nonfixed-grasp", "nonfixed-grasp-impact"})


@dataclass(frozen=True)
class FigureJob:
    """One PNG: ``build(*args, **kwargs)`` returns a matplotlib Figure saved to ``path``.

    ``build`` must be a module-level function and the arguments picklable (arrays, numbers,
    dicts, dataclasses): a worker receives them pickled. ``weight`` is the job's relative
    drawing cost (e.g. its number of axes), used to balance the workers' shares.
    """

    path: Path
    build: Callable[..., Any]
    args: tuple = ()
    kwargs: dict = field(default_factory=dict)
    dpi: float = 110.0
    weight: float = 1.0


def draw(job: FigureJob) -> Path:
    """Draw ``job`` in this process and write its PNG; returns the path."""
    job.build(*job.args, **job.kwargs).savefig(job.path, dpi=job.dpi)
    return Path(job.path)


def configured_workers(env: dict[str, str] | None = None) -> int:
    """The number of drawing processes: ``NSMB_FIGURE_WORKERS`` or the default, at most the
    usable cores; 0 or 1 means figures are drawn in process.

    Raises
    ------
    ValueError
        ``NSMB_FIGURE_WORKERS`` is not an integer >= 0.
    """
    env = os.environ if env is None else env
    text = env.get("NSMB_FIGURE_WORKERS", "").strip()
    if text:
        if not text.isdigit():
            raise ValueError(f"NSMB_FIGURE_WORKERS must be an integer >= 0, got {text!r}")
        wanted = int(text)
    else:
        wanted = DEFAULT_WORKERS
    if not sys.platform.startswith("linux") or not hasattr(os, "fork"):
        return 0
    return min(wanted, len(os.sched_getaffinity(0)))


def idle_cores(loadavg: str | None = None) -> int:
    """Usable cores minus the threads runnable right now (this one included), from the
    fourth field ``running/total`` of ``/proc/loadavg`` (or the given text); the usable
    cores when that cannot be read.

    A worker drawing beside the simulation gains only on an idle core: on a busy machine
    the processes take turns and the workers' own start-up (a second matplotlib import)
    is added time, measured at +0.36 to +1.9 s on a 2-core machine at load 4-7.
    """
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    try:
        text = Path("/proc/loadavg").read_text() if loadavg is None else loadavg
        running = int(text.split()[3].split("/")[0])
    except (OSError, IndexError, ValueError):
        return cores
    return cores - running


def split(jobs: Sequence[FigureJob], n: int) -> list[list[int]]:
    """Indices of ``jobs`` in ``n`` shares of nearly equal total weight (largest first to the
    lightest share; ties to the lowest share), each share in job order; empty shares dropped."""
    shares: list[list[int]] = [[] for _ in range(max(1, n))]
    load = [0.0] * len(shares)
    for i in sorted(range(len(jobs)), key=lambda i: (-jobs[i].weight, i)):
        k = min(range(len(shares)), key=lambda k: (load[k], k))
        shares[k].append(i)
        load[k] += jobs[i].weight
    return [sorted(s) for s in shares if s]


def _read_all(fd: int) -> bytes:
    chunks = []
    try:
        while chunk := os.read(fd, 1 << 20):
            chunks.append(chunk)
    finally:
        os.close(fd)
    return b"".join(chunks)


def _write_all(fd: int, data: bytes) -> None:
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
    except OSError:  # the reader is gone: the parent draws what is missing
        pass
    finally:
        os.close(fd)


def _draw_share(jobs: Sequence[FigureJob], share: Sequence[int]) -> dict[int, str | None]:
    """Draw the jobs of ``share``; per index ``None`` (written) or the error's text."""
    done: dict[int, str | None] = {}
    for i in share:
        try:
            draw(jobs[i])
            done[i] = None
        except Exception as exc:  # noqa: BLE001 (reported; the parent draws it again)
            done[i] = f"{type(exc).__name__}: {exc}"
    return done


def _warm_up() -> None:
    """Import matplotlib's Agg stack and draw one small figure with a mathtext label and a
    PNG encode, so the first real figure finds fonts, parser and encoder loaded."""
    import io

    from nsmb.plots import new_figure

    fig, ax = new_figure((3.0, 2.5))
    ax.plot([0.0, 1.0], [0.0, 1.0])
    ax.set_ylabel(r"$\gamma_{N_1}$ (m/s)")
    fig.savefig(io.BytesIO(), format="png", dpi=20)


def _zygote(jobs_fd: int, result_fd: int, workers: int) -> None:
    """The zygote's life: warm up, read the jobs, fork the other workers, draw, report."""
    os.setpgid(0, 0)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    with contextlib.suppress(Exception):
        _warm_up()
    payload = _read_all(jobs_fd)
    if not payload:  # the run ended without figures
        return
    jobs: list[FigureJob] = pickle.loads(payload)
    shares = split(jobs, workers)
    children = []
    for share in shares[1:]:
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:  # pragma: no cover (a worker; reports through the pipe)
            code = 1
            try:
                os.close(r)
                _write_all(w, pickle.dumps(_draw_share(jobs, share)))
                code = 0
            finally:
                os._exit(code)
        os.close(w)
        children.append((pid, r))
    done = _draw_share(jobs, shares[0]) if shares else {}
    for pid, r in children:
        data = _read_all(r)
        os.waitpid(pid, 0)
        with contextlib.suppress(Exception):
            done.update(pickle.loads(data))
    _write_all(result_fd, pickle.dumps(done))


class FigurePool:
    """A forked zygote that draws :class:`FigureJob` lists (see the module docstring).

    Parameters
    ----------
    workers : int
        Drawing processes (>= 2): the zygote and ``workers - 1`` forks of it.
    """

    def __init__(self, workers: int) -> None:
        if workers < 2:
            raise ValueError(f"workers must be >= 2 for a pool, got {workers}")
        self.workers = int(workers)
        self.drawn = 0  # figures the workers wrote (the rest were drawn in process)
        jobs_r, jobs_w = os.pipe()
        res_r, res_w = os.pipe()
        pid = os.fork()
        if pid == 0:  # pragma: no cover (the zygote)
            code = 1
            try:
                os.close(jobs_w)
                os.close(res_r)
                _zygote(jobs_r, res_w, self.workers)
                code = 0
            finally:
                os._exit(code)
        with contextlib.suppress(OSError):  # also here: a close before the zygote's own call
            os.setpgid(pid, pid)
        os.close(jobs_r)
        os.close(res_w)
        self.pid: int | None = pid
        self._jobs_w: int | None = jobs_w
        self._res_r = res_r

    def submit(self, jobs: Sequence[FigureJob]) -> Callable[[], list[Path]]:
        """Send ``jobs`` to the workers (once per pool); returns ``wait()``, which blocks until
        every figure is written (drawing in process what the workers did not) and returns the
        paths in job order."""
        if self._jobs_w is None:
            raise RuntimeError("a FigurePool draws one list of jobs; this one was used")
        jobs = list(jobs)
        fd, self._jobs_w = self._jobs_w, None
        try:
            payload = pickle.dumps(jobs)
        except Exception:  # an argument that does not pickle: everything in process
            os.close(fd)
            payload = None
        writer = None
        if payload is not None:  # a thread: the zygote reads only after its warm-up
            writer = threading.Thread(target=_write_all, args=(fd, payload), daemon=True)
            writer.start()

        def wait() -> list[Path]:
            done: dict[int, str | None] = {}
            if writer is not None:
                writer.join()
                fd, self._res_r = self._res_r, -1
                data = _read_all(fd)  # until the zygote exits
                with contextlib.suppress(Exception):  # a dead worker: all drawn here
                    done = pickle.loads(data)
            self._reap()
            self.drawn = sum(1 for i in range(len(jobs)) if i in done and done[i] is None)
            return [Path(j.path) if done.get(i, "") is None else draw(j)
                    for i, j in enumerate(jobs)]

        return wait

    def _reap(self) -> None:
        if self.pid is not None:
            os.waitpid(self.pid, 0)
            self.pid = None

    def close(self) -> None:
        """End the workers (their process group, by the zygote's id) and reap the zygote."""
        for fd in (self._jobs_w, self._res_r):
            if fd is not None and fd >= 0:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._jobs_w, self._res_r = None, -1
        if self.pid is not None:
            try:
                os.killpg(self.pid, signal.SIGKILL)
            except OSError:  # no group (yet): the zygote alone
                with contextlib.suppress(OSError):
                    os.kill(self.pid, signal.SIGKILL)
            self._reap()


_active: list[FigurePool] = []


@contextlib.contextmanager
def started(enabled: bool = True, workers: int | None = None, idle: bool | None = None
            ) -> Iterator[FigurePool | None]:
    """Within the block, :func:`save_figures` draws through a :class:`FigurePool` when
    ``enabled``, :func:`configured_workers` allows one, the process runs one thread and a core
    is idle (:func:`idle_cores`; skipped when ``NSMB_FIGURE_WORKERS`` is set, and ``idle``
    given overrides it); the workers end with the block."""
    n = configured_workers() if workers is None else workers
    # fork only a single-threaded process: a lock held by another thread at the fork (the
    # import lock, a stream's) would stay held forever in the workers
    single = threading.active_count() == 1
    if idle is None:  # NSMB_FIGURE_WORKERS set: the workers whatever the load
        idle = "NSMB_FIGURE_WORKERS" in os.environ or idle_cores() >= 1
    pool = FigurePool(n) if enabled and n >= 2 and single and idle else None
    if pool is not None:
        _active.append(pool)
    try:
        yield pool
    finally:
        if pool is not None:
            _active.remove(pool)
            pool.close()


def submit(jobs: Sequence[FigureJob]) -> Callable[[], list[Path]]:
    """Start drawing ``jobs``: in the active pool's workers if there is an unused one, else in
    process at once. Returns ``wait()`` giving the written paths in job order."""
    pool = next((p for p in _active if p._jobs_w is not None), None)
    if pool is None:
        paths = [draw(j) for j in jobs]
        return lambda: paths
    return pool.submit(jobs)


def save_figures(jobs: Sequence[FigureJob]) -> list[Path]:
    """Draw ``jobs`` (see :func:`submit`) and return the written paths in job order."""
    return submit(jobs)()
