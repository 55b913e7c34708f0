import os
import signal

import numpy as np
import pytest

from selfid_cli.runs.signals import STOP_SIGNALS

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session", autouse=True)
def one_blas_thread():
    """As every selfid command does (cli.main): small matrices lose to BLAS threads, and the
    libraries loaded later (scipy's BLAS, sklearn's OpenMP) must get one thread too."""
    from selfid_cli.runs.threads import one_thread
    with one_thread():
        yield


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


@pytest.fixture
def cli(capsys):
    """Run `selfid ARGS...` in this process: (exit code, stdout, stderr)."""
    from selfid_cli.cli.main import main

    def run(*args):
        handlers = {sig: signal.getsignal(sig) for sig in STOP_SIGNALS}
        try:
            with pytest.raises(SystemExit) as exc:
                main([str(a) for a in args])
        finally:  # a command stopped by a signal leaves them ignored (the process would be exiting)
            for sig, handler in handlers.items():
                signal.signal(sig, handler)
        out, err = capsys.readouterr()
        return exc.value.code, out, err
    return run


@pytest.fixture
def toy():
    """The toy backend of tests/toybackend.py, registered for the test only."""
    import toybackend

    from selfid_cli.plants import registry
    registry.register(toybackend.TOY)
    yield toybackend.TOY
    registry.unregister("toy")


@pytest.fixture
def emu(monkeypatch):
    """The byte-level Protocol 2.0 servo emulator behind the real dynamixel-sdk (tests/hwfakes.py)."""
    import hwfakes
    yield from hwfakes.emulator(monkeypatch)


@pytest.fixture
def hwcfg(tmp_path, emu):
    """A hardware config file for the emulator's hand."""
    import hwfakes
    return hwfakes.config_for(tmp_path, emu)
