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
