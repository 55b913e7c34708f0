"""Where a sweep's cells run: joblib on this machine, or a Ray or Dask cluster through its own API.

``backend`` in the experiment file (selfid_cli/sweep.py passes it here):

* unset, or any joblib backend (``loky``, ``multiprocessing``, ``threading``, a backend the caller
  registered and made active with ``joblib.parallel_config``): ``joblib.Parallel``. Results come
  back as the cells finish where the backend can (loky, Dask's joblib backend); a backend that
  cannot (``multiprocessing``, Ray's joblib backend) returns them all at the end instead.
* ``ray``: each cell a Ray task (``ray.wait`` hands back each as it finishes). The cluster is the
  one this process is connected to (``ray.init`` called before), else the one ``RAY_ADDRESS``
  names (``ray://head:10001``, or ``auto`` on a node of the cluster), else a local one of
  ``n_jobs`` CPUs started for the sweep and stopped after it.
* ``dask``: each cell a Dask future (``as_completed``). The client is the one this process made
  (``distributed.Client(...)`` before), else one connected to ``DASK_SCHEDULER_ADDRESS``
  (``tcp://scheduler:8786``), else a ``LocalCluster`` of ``n_jobs`` single-threaded worker
  processes started for the sweep and closed after it.

On a cluster at most ``n_jobs`` cells are in flight (-1: as many as the cluster takes), longest
first as the sweep orders them. Every worker needs selfid installed and the sweep's folder at the
same path (a shared file system); a worker that lacks either says so in its cell's result. A
cluster that cannot be reached, or a library that is not installed, is a ``UserError`` naming it.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from selfid_cli.errors import UserError

CLUSTERS = ("ray", "dask")


class EngineError(UserError):
    """The engine could not run the sweep at all (not installed, unreachable, refused)."""


def in_folder(cwd: str, out: str, fn: Callable[..., dict], *args: Any) -> dict:
    """``fn(*args)`` run from the sweep's working folder ``cwd`` (a cell's paths are relative to it)."""
    if not (Path(cwd) / out).is_dir():
        return {"cell": args[0].info(), "session": str(Path(out)), "status": "error", "skipped": False, "seconds": 0.0,
                "reason": f"the sweep's folder {Path(cwd) / out} is not on this worker ({os.uname().nodename}): "
                          "a cluster's workers need it on a shared file system"}
    os.chdir(cwd)
    return fn(*args)


def run(fn: Callable[..., dict], calls: Sequence[tuple], backend: str | None, jobs: int, out: str,
        stopped: Callable[[], bool]) -> Iterator[dict]:
    """``fn(*call)`` for every call, yielded as each finishes; no new call once ``stopped()``."""
    if backend == "ray":
        yield from _ray(fn, calls, jobs, out, stopped)
    elif backend == "dask":
        yield from _dask(fn, calls, jobs, out, stopped)
    else:
        yield from _joblib(fn, calls, backend, jobs)


def _joblib(fn, calls, backend, jobs) -> Iterator[dict]:
    from joblib import Parallel, delayed, parallel_config
    from joblib.parallel import get_active_backend
    settings = {"n_jobs": jobs} if backend is None else {"n_jobs": jobs, "backend": backend}
    try:
        with parallel_config(**settings):
            active = get_active_backend()[0]
            unordered = getattr(active, "supports_return_generator", False) or jobs == 1
            par = Parallel(return_as="generator_unordered" if unordered else "list")
    except (ValueError, KeyError) as exc:  # an unknown backend, a setting it refuses
        raise EngineError(f"joblib backend {backend or '(the active one)'} cannot run the sweep: {exc}") from None
    with parallel_config(**settings):
        yield from par(delayed(fn)(*c) for c in calls)


def _limit(jobs: int, n: int) -> int:
    return n if jobs is None or jobs < 1 else min(jobs, n)


def _ray(fn, calls, jobs, out, stopped) -> Iterator[dict]:
    if not os.environ.get("RAY_ADDRESS"):  # a cluster of this machine alone: on loopback, not the network
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    try:
        import ray
    except ImportError:
        raise EngineError("backend ray: Ray is not installed here (pip install ray)") from None
    started = False
    if not ray.is_initialized():
        address = os.environ.get("RAY_ADDRESS") or None
        local: dict[str, Any] = {} if address else {"num_cpus": None if jobs < 1 else jobs, "object_store_memory": 100 * 2**20,
                                    "include_dashboard": False}
        try:
            # "local": a new cluster even where a `ray start` left its address in Ray's temp folder
            ray.init(address=address or "local", log_to_driver=False, configure_logging=False, **local)
        except Exception as exc:
            raise EngineError(f"backend ray: cannot start or reach the cluster "
                              f"{address or '(a local one)'}: {type(exc).__name__}: {exc}") from None
        started = True
    task = ray.remote(num_cpus=1, max_retries=0)(in_folder)
    cwd = os.getcwd()
    todo = list(calls)
    pending: list = []
    try:
        while todo or pending:
            while todo and len(pending) < _limit(jobs, len(calls)) and not stopped():
                pending.append(task.remote(cwd, out, fn, *todo.pop(0)))
            if not pending:
                return
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
    finally:
        for ref in pending:
            ray.cancel(ref)
        if started:
            ray.shutdown()


def _dask(fn, calls, jobs, out, stopped) -> Iterator[dict]:
    try:
        import dask
        from distributed import Client, LocalCluster, as_completed, get_client
    except ImportError:
        raise EngineError("backend dask: Dask's distributed is not installed here (pip install distributed)") from None
    own: list = []
    try:
        client = get_client()
    except ValueError:  # no client in this process: the configured scheduler, else a local cluster
        address = dask.config.get("scheduler-address", None)
        try:
            if address:
                client = Client(address, timeout=30)
            else:
                cluster = LocalCluster(n_workers=None if jobs < 1 else jobs, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
                own.append(cluster)
                client = Client(cluster)
        except Exception as exc:
            for c in own:
                c.close()
            raise EngineError(f"backend dask: cannot start or reach the scheduler "
                              f"{address or '(a local cluster)'}: {type(exc).__name__}: {exc}") from None
        own.insert(0, client)
    cwd = os.getcwd()
    todo = list(calls)
    pending = as_completed()
    try:
        for _ in range(_limit(jobs, len(calls))):
            if todo:
                pending.add(client.submit(in_folder, cwd, out, fn, *todo.pop(0), pure=False, retries=0))
        for fut in pending:
            yield fut.result()
            if todo and not stopped():
                pending.add(client.submit(in_folder, cwd, out, fn, *todo.pop(0), pure=False, retries=0))
    finally:
        for fut in pending.futures:
            fut.cancel()
        for c in own:
            c.close()
