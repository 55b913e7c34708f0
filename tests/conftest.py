import os
import signal

import numpy as np
import pytest

from selfid_cli.runs.signals import STOP_SIGNALS

os.environ.setdefault("MPLBACKEND", "Agg")

# The slow tests (`pytest -m "not slow"` leaves them out; the README's test command and CI run
# every test): whole modules that drive subprocesses, signals, the emulated hand, sweeps, the
# live view or a wheel build, and single tests that run whole commands for seconds.
SLOW_MODULES = {"test_hardware", "test_hardware_faults", "test_hardware_quiet", "test_hardware_bus", "test_hardware_messages", "test_durability", "test_durable_order",
                "test_sweep_stop", "test_sweep_report", "test_live", "test_wheel", "test_api_docs",
                "test_report_settings", "test_sweep_order", "test_sweep_engines", "test_startup"}
SLOW_TESTS = ("test_the_fit_equals_scikit_learns_bit_for_bit", "test_a_backend_of_another_package_is_found",
              "test_a_broken_entry_point", "test_ctrl_c_stops_cleanly", "test_a_killed_trace_leaves",
              "test_workspace_holds_every_trajectory", "test_a_toy_backend_explores_and_traces",
              "test_transfer_starts_without_exploring", "test_a_plant_from_the_memo_is_bit_identical",
              "test_a_step_ends_when_the_servos_stop", "test_forgetting_recovers")


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.module.__name__.rsplit(".", 1)[-1] in SLOW_MODULES or item.name.startswith(SLOW_TESTS):
            item.add_marker(pytest.mark.slow)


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


@pytest.fixture
def toy_plain(tmp_path):
    """A config file for the toy backend (tests/blocking.py) whose plant never waits."""
    import blocking
    return blocking.toy_config(tmp_path, name="plain.yaml")[0]


@pytest.fixture
def toy_session(toy, toy_plain, tmp_path, cli):
    """A toy session of 6 exploratory points (and its model)."""
    s = tmp_path / "s"
    code, out, err = cli("explore", "--session", s, "--config", toy_plain, "--initial", "6", "-q")
    assert code == 0, out + err
    return s


@pytest.fixture
def line_file(tmp_path):
    """A one-keypoint trajectory file, 1.5 mm along x."""
    line = tmp_path / "line.yaml"
    line.write_text("keypoints:\n  - [1.5, 0.0]\n")
    return line
