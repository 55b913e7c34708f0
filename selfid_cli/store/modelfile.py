"""The dataset and the models as array files (arrayfile.py): saved, checked, rebuilt.

``dataset.npz``: the arrays U (P, C), dZ (P, 3) and phase (P,) of D. ``model.npz``: for each of
Gamma and Gamma^-1 (``forward``, ``inverse``) the arrays a fitted GP map is made of -- input
standardization, affine mean, inverse length scales, training inputs, Cholesky factor, weights,
target normalization -- and in the header its amplitude and noise, the model's parameters
(ModelParams) and sizes. Loading rebuilds the maps from them through the same code that set them
when the model was fitted (``GPMap._set_cholesky``, ``_set_posterior``), so a loaded model
predicts bit for bit as the one saved (tests/test_session_files.py). Every array is checked
finite and of the shape its map needs before anything is built.

Sessions of selfid before 0.3 saved the same things as joblib pickles (``*.joblib``), whose
loading can run any code the file names. They are never loaded by a command; ``selfid session
migrate`` converts them with ``legacy_load``: an unpickler that admits only numpy's arrays and
dtypes and selfid's model classes, so a file naming anything else is refused before any of it is
built (and an array of Python objects, which joblib would unpickle without that check, too).
"""

from __future__ import annotations

import dataclasses
import io
import pickle
from typing import Any

import numpy as np

from selfid_cli.core.model import Dataset, GPMap, ManipulationModel, ModelParams
from selfid_cli.core.params import ParamError
from selfid_cli.core.records import Phase
from selfid_cli.errors import UserError
from selfid_cli.store import arrayfile

DATASET_KIND, MODEL_KIND = "selfid-dataset", "selfid-model"
_MAP_ARRAYS = {"x_mean_": 1, "x_scale_": 1, "B_": 2, "inv_ls_": 1, "L_": 2, "alpha_": 2, "Xs_train_": 2,
               "y_mean_": 1, "y_std_": 1}


def dataset_bytes(arrays: dict) -> bytes:
    return arrayfile.dumps({"kind": DATASET_KIND, "format": 1, "points": len(arrays["U"])},
                           {"U": arrays["U"], "dZ": arrays["dZ"], "phase": np.asarray(arrays["phase"], dtype="U16")})


def dataset_arrays(data: bytes) -> dict:
    """{U, dZ, phase} of a dataset file (shapes and values checked by the session)."""
    header, arrays = arrayfile.loads(data)
    arrayfile.expect(header, DATASET_KIND, (1,))
    phase = arrays.get("phase")
    if phase is None or phase.dtype.kind != "U" or phase.ndim != 1:
        raise ValueError("array 'phase' is missing or not a list of names")
    return {"U": arrayfile.float_array(arrays, "U", 2), "dZ": arrayfile.float_array(arrays, "dZ", 2), "phase": phase}


def model_bytes(model: ManipulationModel) -> bytes:
    maps: dict[str, Any] = {}
    arrays: dict[str, np.ndarray] = {}
    for side in ("forward", "inverse"):
        g: GPMap = getattr(model, f"{side}_")
        maps[side] = {"amp": float(g.amp_), "noise": float(g.noise_)}
        for name in _MAP_ARRAYS:
            arrays[f"{side}.{name}"] = np.asarray(getattr(g, name), dtype=np.float64)
    header = {"kind": MODEL_KIND, "format": ManipulationModel.FORMAT, "params": dataclasses.asdict(model.params),
              "points": int(model.n_points_), "control_dim": int(model.control_dim_), "maps": maps}
    return arrayfile.dumps(header, arrays)


def _params(values: Any) -> ModelParams:
    if not isinstance(values, dict):
        raise ValueError("the model's params are not a mapping")
    fields = {f.name for f in dataclasses.fields(ModelParams)}
    if set(values) - fields:
        raise ValueError(f"unknown model params {sorted(set(values) - fields)}")
    try:
        kwargs: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}
        return ModelParams(**kwargs)
    except (ParamError, TypeError) as exc:
        raise ValueError(f"model params: {exc}") from None


def _positive(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value) or value <= 0:
        raise ValueError(f"{what} must be a finite number > 0, got {value!r}")
    return float(value)


def _map(params: ModelParams, values: Any, arrays: dict, side: str, n_in: int, n_out: int) -> GPMap:
    if not isinstance(values, dict):
        raise ValueError(f"maps.{side} is not a mapping")
    a = {name: arrayfile.float_array(arrays, f"{side}.{name}", nd) for name, nd in _MAP_ARRAYS.items()}
    n = len(a["Xs_train_"])
    want = {"x_mean_": (n_in,), "x_scale_": (n_in,), "B_": (n_in + 1, n_out), "L_": (n, n), "alpha_": (n, n_out),
            "Xs_train_": (n, n_in), "y_mean_": (n_out,), "y_std_": (n_out,)}
    for name, shape in want.items():
        if a[name].shape != shape:
            raise ValueError(f"array '{side}.{name}' has shape {a[name].shape}, the map needs {shape}")
    if a["inv_ls_"].shape not in ((1,), (n_in,)) or np.any(a["inv_ls_"] <= 0) or np.any(a["x_scale_"] <= 0):
        raise ValueError(f"{side}: length scales and input scales must be positive, of {n_in} inputs")
    g = GPMap(params)
    g.x_mean_, g.x_scale_, g.B_, g.inv_ls_ = a["x_mean_"], a["x_scale_"], a["B_"], a["inv_ls_"]
    g.amp_ = _positive(values.get("amp"), f"maps.{side}.amp")
    g.noise_ = _positive(values.get("noise"), f"maps.{side}.noise")
    g._set_cholesky(a["L_"])
    g._set_posterior(a["Xs_train_"], a["alpha_"], a["y_mean_"], a["y_std_"])
    return g


def model_from_bytes(data: bytes) -> ManipulationModel:
    """The model of a model file, rebuilt; ValueError naming what is wrong."""
    header, arrays = arrayfile.loads(data)
    arrayfile.expect(header, MODEL_KIND, (ManipulationModel.FORMAT,))
    params = _params(header.get("params"))
    C, points, maps = header.get("control_dim"), header.get("points"), header.get("maps")
    for what, v in (("control_dim", C), ("points", points)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"{what} must be a positive integer, got {v!r}")
    assert isinstance(C, int) and isinstance(points, int)
    if not isinstance(maps, dict):
        raise ValueError("'maps' is missing")
    m = ManipulationModel(params)
    m.forward_ = _map(params, maps.get("forward"), arrays, "forward", C, params.pom_dims)
    m.inverse_ = _map(params, maps.get("inverse"), arrays, "inverse", params.pom_dims, C)
    m.n_points_, m.control_dim_, m.format_ = points, C, ManipulationModel.FORMAT
    return m


def checked_dataset(arrays: Any, setup: dict, where: Any) -> Dataset:
    """The session's dataset from its arrays, checked against the session's ``setup``."""
    if not isinstance(arrays, dict) or not {"U", "dZ", "phase"} <= set(arrays):
        raise UserError(f"{where}: not a selfid dataset")
    try:
        U, dZ = np.asarray(arrays["U"], dtype=float), np.asarray(arrays["dZ"], dtype=float)
        phase = [str(p) for p in np.asarray(arrays["phase"]).ravel()]
    except (TypeError, ValueError) as exc:
        raise UserError(f"{where}: not a selfid dataset: {exc}") from None
    C, dims = setup.get("control_dim"), setup.get("pom_dims")
    if U.ndim != 2 or U.shape[1] != C or dZ.ndim != 2 or dZ.shape[1] != 3 or \
            not len(U) == len(dZ) == len(phase):
        raise UserError(f"{where}: arrays of shapes U {U.shape}, dZ {dZ.shape}, phase ({len(phase)},) do not "
                        f"make a dataset of {C} controls and {dims}-D POM motions")
    if not (np.all(np.isfinite(U)) and np.all(np.isfinite(dZ))) or set(phase) - {Phase.EXPLORE, Phase.ADAPT, Phase.MPC}:
        raise UserError(f"{where}: the dataset holds non-finite values or unknown phases")
    return Dataset(U, dZ, phase)


# -- sessions of the joblib format: converted on request only (``selfid session migrate``) ----------
_ALLOWED = {("selfid_cli.core.model", "GPMap"), ("selfid_cli.core.model", "ManipulationModel"),
            ("selfid_cli.core.model", "ModelParams"), ("selfid_cli.core.model", "Dataset"),
            ("joblib.numpy_pickle", "NumpyArrayWrapper"), ("numpy", "dtype"), ("numpy", "ndarray"),
            ("numpy.core.multiarray", "_reconstruct"), ("numpy._core.multiarray", "_reconstruct"),
            ("numpy.core.multiarray", "scalar"), ("numpy._core.multiarray", "scalar"),
            ("builtins", "tuple"), ("builtins", "list"), ("builtins", "dict")}


def legacy_load(data: bytes) -> Any:
    """A joblib file of an older session, admitting only numpy arrays and selfid's model classes
    (anything else: ``pickle.UnpicklingError`` before it is built)."""
    from joblib import numpy_pickle as jnp

    class Restricted(jnp.NumpyUnpickler):
        dispatch = jnp.NumpyUnpickler.dispatch.copy()

        def find_class(self, module: str, name: str) -> Any:
            if (module, name) not in _ALLOWED:
                raise pickle.UnpicklingError(f"the file names {module}.{name}, which a selfid session never holds")
            return super().find_class(module, name)

        def load_build(self) -> None:
            top = self.stack[-2] if len(self.stack) >= 2 else None
            if isinstance(top, jnp.NumpyArrayWrapper):
                state = self.stack[-1]
                dtype = state.get("dtype") if isinstance(state, dict) else None
                if not isinstance(dtype, np.dtype) or dtype.hasobject:
                    raise pickle.UnpicklingError("an array of Python objects, which a selfid session never holds")
            jnp.NumpyUnpickler.load_build(self)

        dispatch[pickle.BUILD[0]] = load_build

    buf = io.BytesIO(data)
    with jnp._validate_fileobject_and_memmap(buf, "", None) as (fobj, _):
        if isinstance(fobj, str):
            raise pickle.UnpicklingError("a joblib file older than joblib 0.10")
        return Restricted("", fobj, True).load()
