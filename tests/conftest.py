"""Suite-wide set-up: under pytest-xdist, each family of numba kernels is compiled once.

On an empty numba cache (a fresh clone, CI) the workers start their first test files at the
same moment, and a kernel that test files on both workers reach while it is still compiling
is compiled by both: the contact solvers, the planar engine loop, the fixed grasp's spatial
loop, the sparse loop (disk-pile) and the plain spatial loop are each used by files that run on both
workers. Here the workers, before their first test, compile :data:`FAMILIES` between them by
running a few steps through the public API: each takes the next family no worker has taken
yet (costliest first, so the shares come out about even), and when none is left waits until
the others' are compiled too and loads them from numba's cache. With a warm cache each family
costs a cache load (a few seconds). A family that fails to warm is left to the tests, which
then report the failure themselves.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
import warnings
from pathlib import Path


def _warm_planar() -> None:
    """The planar engine loop (compiled controller law, prox with Lemke fallback) and the
    planar contact solvers."""
    import numpy as np

    from contact import ContactProblem, solve
    from nsmb.studies import run_scene

    run_scene("bouncing-ball", t_final=0.002)
    run_scene("nonfixed-grasp", t_final=4e-4)
    G = np.array([[2.0, 0.5], [0.5, 1.0]])
    p = ContactProblem(G=G, c=np.array([-1.0, 0.3]), mu=np.array([0.5]))
    for method in ("lemke", "prox"):
        solve(p, method=method)


def _warm_disk_pile() -> None:
    """The engine's sparse loop (disk-pile's contact group) and its solvers."""
    from nsmb.studies import run_scene

    run_scene("disk-pile", {"n": 10}, t_final=0.01)


def _warm_spatial_grasp() -> None:
    """The spatial engine loop with welds and the compiled cascade controller, the serial arm
    kernels (the fixed grasp's compile set) and the spatial contact solver."""
    import numpy as np

    from contact import ContactProblem, solve
    from nsmb.studies import run_scene

    run_scene("fixed-grasp", t_final=2e-3)
    G = np.eye(3) + 0.1
    solve(ContactProblem(G=G, c=np.array([-1.0, 0.2, 0.1]), mu=np.array([0.5]), dim=3))


def _warm_spatial_plain() -> None:
    """The plain spatial loop (no controller, no projection): a sphere above a floor."""
    from nsmb.spatial import Frame, FreeBody, PointContact, SpatialModel, simulate

    ball = FreeBody.solid_sphere(1.0, 0.1)
    model = SpatialModel(bodies=(ball,), contacts=(
        PointContact(Frame.body(0), 0.1, (0, 0, 0), (0, 0, 1), mu=0.3, e_N=0.5),))
    simulate(model, model.state(body_x=[(0, 0, 0.105)]), h=1e-3, t_final=0.01)


#: (name, warm function), costliest first (cold compile on an idle machine: about 60, 50, 35
#: and 20 s); the workers take them in this order, each the next one not yet taken.
FAMILIES = (("spatial-grasp", _warm_spatial_grasp), ("planar", _warm_planar),
            ("disk-pile", _warm_disk_pile), ("spatial-plain", _warm_spatial_plain))


def _pid_alive(path: Path) -> bool:
    try:
        os.kill(int(path.read_text()), 0)
    except (OSError, ValueError):
        return False
    return True


def _claim(d: Path, name: str) -> bool:
    """Take family ``name`` for this process; ``False`` if another worker took it first
    (the pid file appears with its content in one step, so a reader never sees it empty)."""
    tmp = d / f"{name}.{os.getpid()}"
    tmp.write_text(str(os.getpid()))
    try:
        os.link(tmp, d / f"{name}.pid")
    except FileExistsError:
        return False
    finally:
        tmp.unlink()
    return True


def _wait_for(d: Path, name: str, timeout: float = 1800.0) -> None:
    """Wait until family ``name`` is marked done (or its worker is gone, or ``timeout``)."""
    done, pid = d / f"{name}.done", d / f"{name}.pid"
    t0 = time.monotonic()
    while not done.exists():
        waited = time.monotonic() - t0
        if waited > timeout or (pid.exists() and not _pid_alive(pid)) \
                or (waited > 120.0 and not pid.exists()):
            return
        time.sleep(0.2)


def pytest_sessionstart(session) -> None:
    info = getattr(session.config, "workerinput", None)
    if info is None or int(info.get("workercount", 1)) < 2:
        return
    d = Path(tempfile.gettempdir()) / f"nsmb-warm-{info.get('testrunuid', 'run')}"
    d.mkdir(exist_ok=True)
    for name, warm in FAMILIES:
        if not _claim(d, name):
            continue
        t0 = time.perf_counter()
        try:
            warm()
        except Exception as exc:  # the tests of that family report it
            warnings.warn(f"warming the {name} kernels failed: {exc!r}", stacklevel=1)
        finally:
            (d / f"{name}.done").write_text(f"{time.perf_counter() - t0:.1f} {os.getpid()}")
    for name, _ in FAMILIES:
        _wait_for(d, name)
    took = {n: (d / f"{n}.done").read_text() if (d / f"{n}.done").exists() else "?"
            for n, _ in FAMILIES}
    print(f"[{info.get('workerid')} {os.getpid()}] kernels warm (s, by pid): "
          + ", ".join(f"{n} {s}" for n, s in took.items()), file=sys.stderr)
