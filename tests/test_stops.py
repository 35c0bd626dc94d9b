"""The command line's stop handlers: the first Ctrl-C or SIGTERM raises an exception of its own,
a repeated SIGTERM is ignored during the clean-up and a repeated Ctrl-C is a KeyboardInterrupt,
even where a library puts the handler back while it unwinds, and the handlers before are back
afterwards. (The stops of whole runs, in every stage, are in tests/fault_campaign.py.)"""

import os
import signal
import time

import pytest

from mts.cli.app import Interrupted, Terminated, stops_as_exceptions


def _send(signum: int) -> None:
    os.kill(os.getpid(), signum)
    time.sleep(0.5)  # the handler runs in this (main) thread at once; a raise ends the sleep


@pytest.fixture
def terminal_like():
    """Ctrl-C as in a terminal (Python's own handler), SIGTERM as it was; both put back."""
    before = {signum: signal.getsignal(signum) for signum in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    yield before[signal.SIGTERM]
    for signum, handler in before.items():
        signal.signal(signum, handler)


def test_a_repeated_sigterm_is_ignored_and_a_repeated_ctrl_c_interrupts(terminal_like):
    with stops_as_exceptions():
        ours = signal.getsignal(signal.SIGTERM)
        with pytest.raises(Terminated):
            _send(signal.SIGTERM)
        signal.signal(signal.SIGTERM, ours)  # as Lightning's fit puts back the handlers it found
        signal.signal(signal.SIGINT, ours)
        _send(signal.SIGTERM)  # the scheduler again: ignored
        with pytest.raises(KeyboardInterrupt) as second:
            _send(signal.SIGINT)
        assert not isinstance(second.value, Interrupted)
    assert signal.getsignal(signal.SIGTERM) is terminal_like
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_first_ctrl_c_is_interrupted_and_an_ignored_one_stays_ignored(terminal_like):
    with pytest.raises(Interrupted), stops_as_exceptions():
        _send(signal.SIGINT)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a background job of a shell
    with stops_as_exceptions():
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
