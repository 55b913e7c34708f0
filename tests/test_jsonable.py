"""store/durable.py's ``jsonable``: the one way computed values become JSON (the log's messages,
the --json summaries, the hand statistics): strict JSON, numpy made plain, no NaN."""

import json
import math
from pathlib import Path

import numpy as np

from selfid_cli.logs.writer import encode
from selfid_cli.store.durable import jsonable


def test_numpy_tuples_keys_paths_and_non_finite_numbers():
    value = {1: np.array([[1.5, np.nan], [np.inf, -2.0]]), "n": np.int64(3), "f": np.float32(0.5),
             "b": np.bool_(True), "t": (1, math.nan), "p": Path("runs/001-trace.mcap"), "none": None,
             "s": "mpc", "i": np.arange(3), "e": np.zeros((0, 2)), "x": -math.inf}
    got = jsonable(value)
    assert got == {"1": [[1.5, None], [None, -2.0]], "n": 3, "f": 0.5, "b": True, "t": [1, None],
                   "p": "runs/001-trace.mcap", "none": None, "s": "mpc", "i": [0, 1, 2], "e": [], "x": None}
    assert type(got["n"]) is int and type(got["f"]) is float and type(got["b"]) is bool
    json.dumps(got, allow_nan=False)  # strict JSON


def test_a_log_message_is_strict_json():
    assert encode({"t": 3, "z_mm": np.array([1.0, np.nan, 2.0]), "e": np.float64(0.25)}) == \
        b'{"t": 3, "z_mm": [1.0, null, 2.0], "e": 0.25}'
