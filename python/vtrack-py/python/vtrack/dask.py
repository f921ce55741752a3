"""Sweeps on a Dask cluster: ``vtrack.dask.sweep(definition, client, out)``.

Any ``distributed.Client`` works (LocalCluster, dask-jobqueue on Slurm or PBS, Kubernetes).
The cases are cut into batches, one Dask task per batch; each task runs its cases with the
same engine as ``vtrack sweep`` and commits each finished case to ``out/cases/`` the moment it
ends, so ``out`` must be a folder every worker can write (the local disk for a LocalCluster, a
shared file system on a cluster). Cases already committed in ``out`` are not submitted again:
after any stop, the same call goes on. The returned table is the one ``vtrack sweep`` writes
(same case ids, same columns).
"""

from __future__ import annotations

import os as _os
from pathlib import Path as _Path
from typing import Any as _Any, List as _List, Mapping as _Mapping, Optional as _Optional, \
    Union as _Union

import pandas as _pd

from . import _vtrack

__all__ = ["sweep"]


def _run_batch(text: str, base: str, out: str, indices: _List[int]) -> tuple:
    # One thread per task: Dask's workers and threads are the parallelism.
    return _vtrack.sweep_run(text, base, _Path(out), 1, indices, False)


def sweep(definition: _Union[str, _Mapping[str, _Any], _os.PathLike], client: _Any,
          out: _Union[str, _os.PathLike] = "vtrack-sweep",
          batch: _Optional[int] = None) -> _pd.DataFrame:
    """Runs the sweep's cases as Dask tasks of ``batch`` cases (default: about four tasks per
    worker thread) and returns the cases table."""
    src = dict(definition) if isinstance(definition, _Mapping) else _os.fspath(definition)
    text, base = _vtrack.sweep_definition(src)
    out = _Path(out).resolve()
    base = str(_Path(base).resolve())
    (out / "cases").mkdir(parents=True, exist_ok=True)
    plan = _vtrack.sweep_plan(text, base)
    done = set(_vtrack.sweep_committed(out))
    # Invalid cases (no id here) are only recorded, not computed: they go in every time.
    todo = [i for (i, case_id, _error) in plan if not case_id or case_id not in done]
    if todo:
        threads = sum(client.nthreads().values()) or 1
        size = batch or max(1, len(todo) // (4 * threads))
        batches = [todo[k:k + size] for k in range(0, len(todo), size)]
        futures = client.map(_run_batch, [text] * len(batches), [base] * len(batches),
                             [str(out)] * len(batches), batches, pure=False)
        client.gather(futures)
    _vtrack.sweep_tables(text, base, out)
    return _pd.read_csv(out / "cases.csv")
