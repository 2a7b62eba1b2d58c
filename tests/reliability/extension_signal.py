"""Child process of the extension-import interrupt test: ``nsmb ARGS`` that signals itself
while a compiled extension module initialises.

``python -m tests.reliability.extension_signal MARKER ARGS...`` runs the ``nsmb`` console
script on ``ARGS`` with a profile function that, once ``nsmb``'s handlers are installed, at
the first Python function called from
inside a compiled extension's initialisation (``ExtensionFileLoader.create_module`` or
``exec_module`` lower on the stack, the function itself outside the import system: numpy's
``_multiarray_umath`` importing Python modules from C, for one), writes the extension's
name to the file ``MARKER`` and sends the process ``SIGINT`` with :func:`os.kill`. A signal
sent from the parent after a fixed delay lands there only now and then (matplotlib's
``ft2font`` did, once in a suite run); this one lands there every time.
"""

from __future__ import annotations

import importlib.machinery
import os
import signal
import sys
from pathlib import Path


def _extension(frame) -> str | None:
    """The name of the extension whose initialisation ``frame`` runs inside, if any."""
    f = frame.f_back
    while f is not None:
        loader = f.f_locals.get("self") if f.f_code.co_name in ("create_module",
                                                                  "exec_module") else None
        if isinstance(loader, importlib.machinery.ExtensionFileLoader):
            return loader.name
        f = f.f_back
    return None


def main() -> int:
    """Set the profile function, then run the ``nsmb`` console script on the arguments."""
    marker = Path(sys.argv[1])
    sys.argv = ["nsmb", *sys.argv[2:]]

    def profile(frame, event, arg):
        if event != "call" or frame.f_code.co_filename.startswith("<frozen"):
            return
        handlers = sys.modules.get("nsmb.interrupt")
        if not getattr(handlers, "_state", {}).get("installed"):
            return  # before nsmb's handlers, SIGINT is ignored
        name = _extension(frame)
        if name is not None:
            sys.setprofile(None)
            marker.write_text(name)
            os.kill(os.getpid(), signal.SIGINT)

    from nsmb.cli import console_main

    sys.setprofile(profile)
    return console_main()


if __name__ == "__main__":
    raise SystemExit(main())
