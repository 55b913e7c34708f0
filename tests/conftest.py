import os

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session", autouse=True)
def one_blas_thread():
    """As every selfid command does (cli.main): small matrices lose to BLAS threads."""
    from threadpoolctl import threadpool_limits
    with threadpool_limits(limits=1):
        yield


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


@pytest.fixture
def cli(capsys):
    """Run `selfid ARGS...` in this process: (exit code, stdout, stderr)."""
    from selfid_cli.cli import main

    def run(*args):
        with pytest.raises(SystemExit) as exc:
            main([str(a) for a in args])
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
