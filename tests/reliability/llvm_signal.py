"""Child process of the compile-interrupt tests: ``nsmb ARGS`` that signals itself from
inside LLVM.

``python -m tests.reliability.llvm_signal SIGNAL MARKER ARGS...`` runs the ``nsmb`` console
script on ``ARGS`` with a watcher thread. The watcher samples the main thread's Python stack
every 5 ms; once the main thread has been inside one call of an LLVM function that emits
machine code (``LLVMPY_FinalizeObject``, ``LLVMPY_GetFunctionAddress``: the calls during
which LLVM calls back into Python with the object code) for 0.1 s, it sends the process
``SIGNAL`` with :func:`os.kill` and writes the function's name to the file ``MARKER``. A
signal sent from the parent after a fixed delay lands inside such a call only some of the
time; this one lands there every time, so the tests see the failure the deferral in
:mod:`nsmb.interrupt` prevents.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from pathlib import Path

#: LLVM calls that run the code generator and hand the object code to numba's callback
EMITTING = ("LLVMPY_FinalizeObject", "LLVMPY_GetFunctionAddress")
DWELL_S = 0.1
_FFI = str(Path("llvmlite", "binding", "ffi.py"))


def _llvm_call(frame) -> str | None:
    """The name of the LLVM function the main thread is calling, if its top frame is
    llvmlite's call wrapper."""
    if frame is None or not frame.f_code.co_filename.endswith(_FFI) \
            or frame.f_code.co_name != "__call__":
        return None
    wrapper = frame.f_locals.get("self")
    return getattr(getattr(wrapper, "_cfn", None), "__name__", None)


def watch(signum: int, marker: Path) -> None:
    """Send ``signum`` once the main thread has spent :data:`DWELL_S` in one emitting call."""
    main = threading.main_thread().ident
    current, since = None, 0.0
    while True:
        frame = sys._current_frames().get(main)
        name = _llvm_call(frame)
        now = time.monotonic()
        if name in EMITTING:
            if frame is not current:
                current, since = frame, now
            elif now - since >= DWELL_S:
                marker.write_text(name)
                os.kill(os.getpid(), signum)
                return
        else:
            current = None
        time.sleep(0.005)


def main() -> int:
    """Start the watcher, then the ``nsmb`` console script on the remaining arguments."""
    signum = getattr(signal, sys.argv[1])
    marker = Path(sys.argv[2])
    sys.argv = ["nsmb", *sys.argv[3:]]
    threading.Thread(target=watch, args=(signum, marker), daemon=True).start()
    from nsmb.cli import console_main

    return console_main()


if __name__ == "__main__":
    raise SystemExit(main())
