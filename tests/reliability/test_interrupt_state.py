"""A stop request ends with the command that received it: later runs in the same process
(a notebook, a test session) are not stopped by it."""

import signal

from nsmb import interrupt
from nsmb.studies import run_scene


def test_a_request_inside_the_cli_block_does_not_stop_later_runs():
    with interrupt.installed(), interrupt.armed():
        interrupt._handler(signal.SIGINT, None)  # what the installed handler does on Ctrl-C
        assert interrupt.requested() == signal.SIGINT
    assert interrupt.requested() is None and interrupt.reason() is None
    tr = run_scene("bouncing-ball", {}, t_final=0.05)
    assert tr.n_steps == 500 and not tr.metadata.get("stopped_early")


def test_a_signal_while_llvmlite_or_numba_is_half_imported_is_handled(monkeypatch):
    """A signal during ``import llvmlite.binding.ffi`` (or numba's compiler lock module)
    finds the module in ``sys.modules`` without its attributes yet: asking whether the
    thread is inside LLVM must answer, not raise AttributeError inside the handler (seen as
    a traceback from a SIGINT 0.6 s into ``nsmb problems``)."""
    import sys
    import types

    monkeypatch.setitem(sys.modules, "llvmlite.binding.ffi",
                        types.ModuleType("llvmlite.binding.ffi"))
    monkeypatch.setitem(sys.modules, "numba.core.compiler_lock",
                        types.ModuleType("numba.core.compiler_lock"))
    assert interrupt.in_llvm() is False
