"""Stop signals by a flag (selfid_cli.runs.signals): the first raises, later ones are ignored, and a
critical section is never cut short. Signals are raised in this thread (signal.raise_signal:
delivered before it returns), so nothing here depends on timing."""

import signal

import pytest

from selfid_cli.runs import signals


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


def test_a_signal_while_deferred_is_held_and_taken_not_raised():
    with signals.guard():
        with signals.deferred():  # the run being saved
            with signals.critical():  # a log write inside the save: its end raises nothing either
                signal.raise_signal(signal.SIGTERM)
            signal.raise_signal(signal.SIGINT)
        assert signals.take() == signal.SIGTERM  # the caller reports it, once
        assert signals.take() is None
        with signals.critical():  # taken: not raised later either
            pass
        assert signals.received() == 2


def test_signals_raise_as_terminated_and_are_named():
    with signals.guard():
        with pytest.raises(signals.Terminated) as exc:
            signal.raise_signal(signal.SIGHUP)
    assert exc.value.code == 129 and signals.signum_of(exc.value) == signal.SIGHUP
    assert signals.signum_of(KeyboardInterrupt()) == signal.SIGINT and signals.signum_of(SystemExit(143)) is None
    assert [signals.name(s) for s in (signal.SIGINT, signal.SIGTERM)] == ["Ctrl-C", "SIGTERM"]


def test_modes_let_a_sweep_hear_a_signal_and_stop_on_the_second():
    heard = []
    with signals.guard(), signals.listen(heard.append):
        with signals.mode("note"):  # a worker between cells
            signal.raise_signal(signal.SIGTERM)
            with signals.mode("raise"):  # a cell: starts afresh, the first raises
                with pytest.raises(KeyboardInterrupt):
                    signal.raise_signal(signal.SIGINT)
        with signals.mode("note, then raise"):  # a sweep's main process
            signal.raise_signal(signal.SIGINT)
            with pytest.raises(signals.Terminated):
                signal.raise_signal(signal.SIGTERM)  # the second: a hard stop
            signal.raise_signal(signal.SIGHUP)  # once: the hard stop is not cut short either
        assert heard == [signal.SIGTERM, signal.SIGINT, signal.SIGINT, signal.SIGTERM, signal.SIGHUP]
        assert signals.stopping() == signal.SIGTERM  # heard there: the command is stopping
        signal.raise_signal(signal.SIGINT)  # ... and what comes after is ignored


def test_a_forked_child_is_a_plain_process_that_sigterm_ends():
    # multiprocessing's fork workers (the sweep's `multiprocessing` engine) inherited the sweep's
    # 'note' mode: a pool's terminate (SIGTERM) was only noted, the worker waited on, and the sweep
    # joining it hung (seen in CI). The child starts with the default handlers and no guard.
    import os
    before = signal.getsignal(signal.SIGTERM)
    with signals.guard(), signals.mode("note"):
        assert signal.getsignal(signal.SIGTERM) is not before
        r, w = os.pipe()
        idle, _never = os.pipe()  # nothing is written to it: reading it blocks
        pid = os.fork()
        if pid == 0:  # the child: report what it has, then wait for the SIGTERM that must end it
            try:
                state = (signal.getsignal(signal.SIGTERM) is before, signals.stopping() is None)
                os.write(w, b"ok" if all(state) else b"no")
                signal.alarm(30)  # without the reset SIGTERM is only noted: end by SIGALRM, not hang
                os.read(idle, 1)  # blocks: only a signal ends this process
            finally:
                os._exit(3)
        seen = os.read(r, 2)
        os.kill(pid, signal.SIGTERM)
        _, status = os.waitpid(pid, 0)
        for fd in (r, w, idle, _never):
            os.close(fd)
    assert seen == b"ok"
    assert os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGTERM
