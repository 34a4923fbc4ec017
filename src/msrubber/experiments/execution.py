"""Running many independent tasks: a local process pool or Dask distributed, with resumable results.

* **Local** (default): ``concurrent.futures.ProcessPoolExecutor``. On Linux the workers are forked
  after the parent has compiled the kernels (a warm-up run), so no worker compiles them again; numba's
  on-disk cache serves the other start methods.
* **Cluster:** Dask distributed, selected by ``scheduler="tcp://HOST:PORT"`` or the environment
  variable ``MSRUBBER_DASK_SCHEDULER`` (no home-made scheduler).
* **Nothing lost:** each finished task is written at once to ``DIR/parts/<key>.json`` (atomically:
  a temporary file renamed into place, so a partial file is never taken for a complete one). A job
  started again with the same arguments and ``DIR`` skips the tasks whose part exists; a manifest
  with a hash of the arguments refuses a folder that belongs to other arguments.
* **Determinism:** every task's randomness comes from its own key (see :func:`task_seed`), so results
  depend only on the seed, never on the number of workers or the order of completion.
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import math
import os
import sys
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
from tqdm import tqdm

from .._io import atomic_write_text, ensure_dir, read_json
from ..exceptions import InputError, MSRubberWarning

__all__ = ["task_seed", "run_tasks", "job_hash", "SCHEDULER_ENV"]

#: environment variable that selects a Dask scheduler address
SCHEDULER_ENV = "MSRUBBER_DASK_SCHEDULER"


def task_seed(seed: int, *key: int) -> int:
    """A 32-bit seed for one task, from the job seed and the task's indices (numpy SeedSequence)."""
    return int(np.random.SeedSequence([int(seed), *map(int, key)]).generate_state(1)[0])


def job_hash(config: dict) -> str:
    """Stable hash of a job's arguments (JSON with sorted keys)."""
    return hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _check_dir(out_dir: Path, config: dict) -> None:
    """Refuse a folder that is not a folder, or holds a job with other arguments or a corrupted manifest."""
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--out {str(out_dir)!r} is a file, not a folder")
    manifest = out_dir / "manifest.json"
    if not manifest.exists():
        return
    fix = "delete the folder or use another --out"
    old = read_json(manifest, "job manifest", InputError)
    if not (isinstance(old, dict) and isinstance(old.get("hash"), str)):
        raise InputError(f"{manifest}: the job manifest is corrupted (expected an object with a 'hash'); {fix}")
    h = job_hash(config)
    if old["hash"] != h:
        raise InputError(f"{out_dir} holds results of a job with other arguments (hash {old['hash']} != {h}); {fix}")


def _start_dir(out_dir: Path, config: dict) -> Path:
    """Create the job folder and its manifest (when the first result is ready, so that a job that fails
    before any result leaves no folder behind)."""
    parts = ensure_dir(out_dir / "parts")
    manifest = out_dir / "manifest.json"
    if not manifest.exists():
        atomic_write_text(manifest, json.dumps({"hash": job_hash(config), "config": config}, indent=2, default=str)
                          + "\n", immediate=True)
    for stale in parts.glob(".msrubber-*.part*"):  # temporary files of an interrupted write
        stale.unlink(missing_ok=True)
    return parts


def _load_parts(parts: Path, keys: set, valid: Callable[[object], bool] | None) -> dict:
    """Finished tasks' results from the part files of a job folder: ``{key: result}``.

    A part file holds ``{"results": {key: result, ...}}`` (one batch of tasks), or one result (the
    format of msrubber 0.1, its key the file name). A damaged file or result is reported and its tasks
    are done again.
    """
    found: dict = {}
    if not parts.is_dir():
        return found
    for path in sorted(parts.glob("*.json")):
        try:
            value = read_json(path, "result file", InputError)
        except InputError as exc:
            warnings.warn(f"{exc}; its tasks are run again", MSRubberWarning, stacklevel=3)
            continue
        batch = value.get("results") if isinstance(value, dict) and set(value) == {"results"} else {path.stem: value}
        if not isinstance(batch, dict):
            batch = {path.stem: None}
        for key, result in batch.items():
            if key not in keys:
                continue
            if valid is not None and not valid(result):
                warnings.warn(f"{path}: the result of task {key} has the wrong shape; the task is run again",
                              MSRubberWarning, stacklevel=3)
                continue
            found[key] = result
    return found


def _run_batch(fn, payloads):
    """Run ``fn`` on each payload of a batch (one pool or Dask task)."""
    return [fn(p) for p in payloads]


def _batches(todo: list, workers: int, per_worker: int = 32, largest: int = 64) -> list:
    """Consecutive batches of tasks: about ``per_worker`` batches per worker (balance), at most ``largest``
    tasks each (progress and resumability), so that the pool's per-task cost is amortised."""
    size = max(1, min(largest, math.ceil(len(todo) / (max(1, workers) * per_worker))))
    return [todo[i:i + size] for i in range(0, len(todo), size)]


def _progress_bar(enabled: bool, **kwargs):
    """A tqdm bar on stderr, only when stderr is a terminal (never in logs or pipes)."""
    if not (enabled and sys.stderr.isatty()):
        return None

    return tqdm(dynamic_ncols=True, mininterval=0.5, file=sys.stderr, **kwargs)


def run_tasks(fn: Callable[[object], list], tasks: Sequence[tuple[str, object]], *, out_dir=None, config=None,
              workers: int | None = None, scheduler: str | None = None, progress: bool = True,
              desc: str = "runs", runs_per_task: int = 1, warmup: Callable[[], None] | None = None,
              scheduler_timeout: float = 10.0, valid: Callable[[object], bool] | None = None):
    """Run ``fn(payload)`` for every ``(key, payload)`` of ``tasks``; returns ``{key: result}``.

    ``fn`` must be a picklable top-level function that returns JSON-serialisable results. With
    ``out_dir``, results are written as they complete and finished keys are skipped on a new start
    (``valid(result)`` says whether a stored result has the right shape; a damaged one is done again).
    ``runs_per_task`` only scales the progress bar's rate (simulations per task). A Dask scheduler that
    does not answer within ``scheduler_timeout`` [s] is an error.

    Raises
    ------
    InputError
        For a folder of another job, a corrupted manifest, an unreachable scheduler, or workers < 1.
    """
    results: dict[str, object] = {}
    todo = list(tasks)
    out = None if out_dir is None else Path(out_dir)
    config = config or {}
    if workers is not None and workers < 1:
        raise InputError(f"workers = {workers!r} must be >= 1")
    if not (math.isfinite(scheduler_timeout) and scheduler_timeout > 0):
        raise InputError(f"scheduler timeout = {scheduler_timeout!r} s must be > 0")
    if out is not None:
        _check_dir(out, config)
        results.update(_load_parts(out / "parts", {k for k, _ in todo}, valid))
        todo = [(k, p) for k, p in todo if k not in results]
    scheduler = scheduler or os.environ.get(SCHEDULER_ENV) or None
    if not todo:
        return results
    client = _dask_client(scheduler, scheduler_timeout) if scheduler else None
    parts = None
    bar = _progress_bar(progress, total=len(tasks) * runs_per_task, initial=len(results) * runs_per_task, desc=desc,
                        unit="run")

    def done(batch, values):
        """A batch of tasks has finished: keep its results, and write them as one part file."""
        nonlocal parts
        keys = [k for k, _ in batch]
        results.update(zip(keys, values))
        if out is not None:
            if parts is None:
                parts = _start_dir(out, config)
            atomic_write_text(parts / f"{keys[0]}.json", json.dumps({"results": dict(zip(keys, values))}),
                              immediate=True)
        if bar is not None:
            bar.update(runs_per_task * len(keys))

    try:
        if client is not None:
            _run_dask(fn, todo, client, done, prefix=job_hash(config))
        elif (workers or 1) == 1:
            for batch in _batches(todo, 1):
                done(batch, _run_batch(fn, [p for _, p in batch]))
        else:
            if warmup is not None:
                warmup()  # compile in the parent; forked workers inherit the compiled kernels
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = {pool.submit(_run_batch, fn, [p for _, p in b]): b for b in _batches(todo, workers)}
                try:
                    for fut in as_completed(futures):
                        done(futures[fut], fut.result())
                except BaseException:
                    for f in futures:
                        f.cancel()
                    raise
    finally:
        if bar is not None:
            bar.close()
        if client is not None and scheduler and isinstance(scheduler, str):
            client.close()
    return results


def _dask_client(scheduler, timeout: float):
    """A Dask client for ``scheduler`` (an address, or an existing Client), within ``timeout`` [s]."""
    if not isinstance(scheduler, str):
        return scheduler
    try:
        from dask.distributed import Client
    except ImportError:  # pragma: no cover - depends on the installation
        raise InputError("--scheduler needs Dask distributed: pip install 'msrubber[dask]'") from None

    quiet = [logging.getLogger(n) for n in ("distributed", "distributed.client", "distributed.comm")]
    levels = [lg.level for lg in quiet]
    for lg in quiet:
        lg.setLevel(logging.CRITICAL)
    try:
        return Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as exc:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"cannot reach the Dask scheduler at {scheduler!r} within {timeout:g} s ({why[:160]})") from None
    finally:
        for lg, lv in zip(quiet, levels):
            lg.setLevel(lv)


def _run_dask(fn, todo, client, done, prefix: str):
    from dask.distributed import as_completed as dask_completed

    n_workers = max(1, len(client.scheduler_info().get("workers", {})))
    batches = _batches(todo, n_workers)
    futures = client.map(functools.partial(_run_batch, fn), [[p for _, p in b] for b in batches],
                         key=[f"msrubber-{prefix}-{b[0][0]}-{len(b)}" for b in batches], pure=False)
    by_key = {f.key: b for f, b in zip(futures, batches)}
    for fut in dask_completed(futures):
        done(by_key[fut.key], fut.result())
