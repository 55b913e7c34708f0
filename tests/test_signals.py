"""Stop signals by a flag (selfid_cli.signals): the first raises, later ones are ignored, and a
critical section is never cut short. Signals are raised in this thread (signal.raise_signal:
delivered before it returns), so nothing here depends on timing."""

import signal

import pytest

from selfid_cli import signals


def test_the_first_signal_raises_and_the_rest_of_the_burst_is_ignored():
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt):
        with signals.guard():
            signal.raise_signal(signal.SIGINT)
    with signals.guard():
        with pytest.raises(SystemExit) as exc:
            signal.raise_signal(signal.SIGTERM)
        for _ in range(10):  # the cleanup goes on whatever else arrives
            signal.raise_signal(signal.SIGINT)
            signal.raise_signal(signal.SIGHUP)
        assert signals.stopping() == signal.SIGTERM and signals.received() == 21
    assert exc.value.code == 128 + signal.SIGTERM
    assert signal.getsignal(signal.SIGINT) is before  # restored (not the CLI's guard)


def test_a_critical_section_finishes_before_the_signal_is_raised():
    done = []
    with signals.guard():
        with pytest.raises(SystemExit) as exc:
            with signals.critical():
                signal.raise_signal(signal.SIGHUP)
                signal.raise_signal(signal.SIGINT)
                done.append("released")
        assert done == ["released"] and exc.value.code == 128 + signal.SIGHUP


def test_the_clis_guard_ignores_signals_after_a_stop():
    before = {sig: signal.getsignal(sig) for sig in signals.STOP_SIGNALS}
    try:
        with pytest.raises(KeyboardInterrupt):
            with signals.guard(exiting=True):
                signal.raise_signal(signal.SIGINT)
        assert all(signal.getsignal(sig) == signal.SIG_IGN for sig in signals.STOP_SIGNALS)
    finally:
        for sig, handler in before.items():
            signal.signal(sig, handler)
