"""Session files whose loading cannot run code: a JSON header and plain numeric arrays in a zip.

A file is a zip archive (the ``.npz`` layout numpy uses) of ``header.json`` -- plain values: a
kind, a format, what the arrays mean -- and one ``NAME.npy`` per array, read with
``allow_pickle=False``: numbers and fixed-width strings only, never an object. Nothing in it is
imported or called on loading (a pickle -- joblib's format -- can run any code it names; a
session may come from a colleague). Reading is bounded: at most ``MAX_MEMBERS`` members and
``MAX_BYTES`` once uncompressed, checked against the zip's directory before anything is
inflated, so a zip bomb is refused before it grows. Writing is deterministic (fixed member
dates, sorted order), so the same data give the same bytes and the same sha256.

A problem is ``ValueError`` with one line saying what; the session names the file.
"""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np

HEADER = "header.json"
MAX_MEMBERS = 256
MAX_BYTES = 1 << 30  # 1 GiB uncompressed: a dataset of ~10^7 points; far past any session (10^4 points)
_DATE = (1980, 1, 1, 0, 0, 0)


def _member(zf: zipfile.ZipFile, name: str, data: bytes) -> None:
    info = zipfile.ZipInfo(name, date_time=_DATE)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o644 << 16
    zf.writestr(info, data, compresslevel=6)


def dumps(header: dict, arrays: dict[str, np.ndarray]) -> bytes:
    """The bytes of a file holding ``header`` (JSON values) and ``arrays`` (numeric or string)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        _member(zf, HEADER, json.dumps(header, sort_keys=True, allow_nan=False).encode())
        for name in sorted(arrays):
            a = np.asarray(arrays[name])
            if a.dtype.hasobject:
                raise ValueError(f"array {name!r} holds Python objects; only numbers and strings are saved")
            npy = io.BytesIO()
            np.lib.format.write_array(npy, a, allow_pickle=False)
            _member(zf, f"{name}.npy", npy.getvalue())
    return buf.getvalue()


def loads(data: bytes) -> tuple[dict, dict[str, np.ndarray]]:
    """(header, arrays) of a file made by ``dumps``; ValueError if it is not one."""
    if not data.startswith(b"PK"):
        raise ValueError("not a selfid array file (an older session's joblib file, or another format)")
    try:
        zf = zipfile.ZipFile(io.BytesIO(data))
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise ValueError(f"not a readable array file: {exc}") from None
    with zf:
        infos = zf.infolist()
        if len(infos) > MAX_MEMBERS:
            raise ValueError(f"{len(infos)} members (at most {MAX_MEMBERS})")
        total = sum(i.file_size for i in infos)
        if total > MAX_BYTES:
            raise ValueError(f"{total} bytes uncompressed (at most {MAX_BYTES}): refusing to inflate it")
        names = [i.filename for i in infos]
        if HEADER not in names:
            raise ValueError(f"no {HEADER}")
        try:
            header = json.loads(zf.read(HEADER))
            arrays = {}
            for name in names:
                if name == HEADER:
                    continue
                if not name.endswith(".npy"):
                    raise ValueError(f"unexpected member {name!r}")
                arrays[name[:-4]] = np.lib.format.read_array(io.BytesIO(zf.read(name)), allow_pickle=False)
        except (zipfile.BadZipFile, OSError, EOFError, UnicodeDecodeError) as exc:
            raise ValueError(f"damaged: {exc}") from None
        except ValueError as exc:  # json's, and numpy's (a pickled array refused, a bad .npy header)
            raise ValueError(f"damaged: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
    if not isinstance(header, dict):
        raise ValueError(f"{HEADER} is not a JSON object")
    return header, arrays


def expect(header: dict, kind: str, formats: tuple[int, ...]) -> None:
    """The header says it is a file of ``kind`` in one of ``formats``."""
    if header.get("kind") != kind:
        raise ValueError(f"not a {kind} (kind {header.get('kind')!r})")
    if header.get("format") not in formats:
        raise ValueError(f"a {kind} of unknown format {header.get('format')!r} (known: {', '.join(map(str, formats))})")


def float_array(arrays: dict[str, np.ndarray], name: str, ndim: int) -> np.ndarray:
    """``arrays[name]``: finite float64 with ``ndim`` dimensions, else ValueError."""
    a = arrays.get(name)
    if a is None:
        raise ValueError(f"array {name!r} is missing")
    if a.dtype.kind not in "fiu" or a.ndim != ndim:
        raise ValueError(f"array {name!r} is {a.dtype} of shape {a.shape}, expected {ndim}-D numbers")
    a = np.asarray(a, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"array {name!r} holds non-finite values")
    return a
