"""Suite-wide set-up: under pytest-xdist, each family of numba kernels is compiled once.

On an empty numba cache (a fresh clone, CI) the workers start their first test files at the
same moment and each compiles the same kernels: the contact solvers and the planar engine loop
were compiled by both workers, about half of the suite's compile time. Here each worker, before
its first test, compiles one family of kernels (:data:`FAMILIES`, assigned round-robin by
worker number) by running a few steps through the public API, then waits until the other
families are compiled too and loads them from numba's cache. With a warm cache each family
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


def _warm_spatial() -> None:
    """The spatial engine loop with welds and the compiled cascade controller, the serial arm
    kernels (the fixed grasp's compile set) and the spatial contact solver."""
    import numpy as np

    from contact import ContactProblem, solve
    from nsmb.studies import run_scene

    run_scene("fixed-grasp", t_final=2e-3)
    G = np.eye(3) + 0.1
    solve(ContactProblem(G=G, c=np.array([-1.0, 0.2, 0.1]), mu=np.array([0.5]), dim=3))


#: (name, warm function); worker ``k`` warms family ``k mod len(FAMILIES)``.
FAMILIES = (("planar", _warm_planar), ("spatial", _warm_spatial))


def _pid_alive(path: Path) -> bool:
    try:
        os.kill(int(path.read_text()), 0)
    except (OSError, ValueError):
        return False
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
    k = int(str(info.get("workerid", "gw0")).removeprefix("gw") or 0)
    d = Path(tempfile.gettempdir()) / f"nsmb-warm-{info.get('testrunuid', 'run')}"
    d.mkdir(exist_ok=True)
    mine = [f for i, f in enumerate(FAMILIES) if i % int(info["workercount"]) == k]
    for name, warm in mine:
        (d / f"{name}.pid").write_text(str(os.getpid()))
        t0 = time.perf_counter()
        try:
            warm()
        except Exception as exc:  # the tests of that family report it
            warnings.warn(f"warming the {name} kernels failed: {exc!r}", stacklevel=1)
        finally:
            (d / f"{name}.done").write_text(f"{time.perf_counter() - t0:.1f}")
    for name, _ in FAMILIES:
        _wait_for(d, name)
    took = {n: (d / f"{n}.done").read_text() if (d / f"{n}.done").exists() else "?"
            for n, _ in FAMILIES}
    print(f"[{info.get('workerid')}] kernels warm: "
          + ", ".join(f"{n} {s} s" for n, s in took.items()), file=sys.stderr)
