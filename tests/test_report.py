"""What a run was, read from its /run message: the RunInfo it carries, or, in logs written before
RunInfo held the whole record, the /run fields and the configuration snapshot."""

from selfid_cli.report.runs import run_info
from selfid_cli.runinfo import RunInfo

CONFIG = {"algorithm": {"mpc": {"sigma": 0.3}}}


def test_run_info_is_read_from_the_typed_record_not_the_configuration():
    info = RunInfo(command="transfer", variant="paper", seed=4, backend="sim", object="apple", object_spec="apple",
                   initial=0, sigma=0.1, trajectory="pi", source_object="orange_cube")
    msg = {"command": "trace", "variant": "default", "seed": 0, "info": {**info.to_dict(), "config": CONFIG}}
    assert run_info(msg) == info


def test_a_log_from_before_run_info_takes_sigma_from_its_configuration():
    msg = {"command": "trace", "variant": "paper", "seed": 3,
           "info": {"trajectory": "pi", "initial": 20, "object": "apple", "backend": "sim", "config": CONFIG}}
    info = run_info(msg)
    assert (info.command, info.variant, info.seed, info.sigma) == ("trace", "paper", 3, 0.3)
    assert (info.object, info.trajectory, info.initial) == ("apple", "pi", 20)


def test_a_log_without_sigma_anywhere_reports_none():
    info = run_info({"command": "explore", "variant": "default", "seed": 0, "info": {"object": "apple"}})
    assert info.sigma is None and info.command == "explore"
