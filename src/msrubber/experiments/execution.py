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

import hashlib
import json
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from .._io import atomic_write_text
from ..exceptions import InputError

__all__ = ["task_seed", "run_tasks", "job_hash", "SCHEDULER_ENV"]

#: environment variable that selects a Dask scheduler address
SCHEDULER_ENV = "MSRUBBER_DASK_SCHEDULER"


def task_seed(seed: int, *key: int) -> int:
    """A 32-bit seed for one task, from the job seed and the task's indices (numpy SeedSequence)."""
    return int(np.random.SeedSequence([int(seed), *map(int, key)]).generate_state(1)[0])


def job_hash(config: dict) -> str:
    """Stable hash of a job's arguments (JSON with sorted keys)."""
    return hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _prepare_dir(out_dir: Path, config: dict) -> Path:
    parts = out_dir / "parts"
    parts.mkdir(parents=True, exist_ok=True)
    manifest = out_dir / "manifest.json"
    h = job_hash(config)
    if manifest.exists():
        try:
            old = json.loads(manifest.read_text())
        except json.JSONDecodeError:
            old = {}
        if old.get("hash") != h:
            raise InputError(f"{out_dir} holds results of a job with other arguments (hash {old.get('hash')} != {h}); "
                             "use another --out or delete the folder")
    else:
        atomic_write_text(manifest, json.dumps({"hash": h, "config": config}, indent=2, default=str) + "\n")
    for stale in parts.glob(".*.part*"):  # temporary files of an interrupted write
        stale.unlink(missing_ok=True)
    return parts


def _load_part(path: Path):
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None


def run_tasks(fn: Callable[[object], list], tasks: Sequence[tuple[str, object]], *, out_dir=None, config=None,
              workers: int | None = None, scheduler: str | None = None, progress: bool = True,
              desc: str = "runs", runs_per_task: int = 1, warmup: Callable[[], None] | None = None):
    """Run ``fn(payload)`` for every ``(key, payload)`` of ``tasks``; returns ``{key: result}``.

    ``fn`` must be a picklable top-level function that returns JSON-serialisable results. With
    ``out_dir``, results are written as they complete and finished keys are skipped on a new start.
    ``runs_per_task`` only scales the progress bar's rate (simulations per task).
    """
    results: dict[str, object] = {}
    todo = list(tasks)
    parts = None
    if out_dir is not None:
        parts = _prepare_dir(Path(out_dir), config or {})
        remaining = []
        for key, payload in todo:
            old = _load_part(parts / f"{key}.json")
            if old is not None:
                results[key] = old
            else:
                remaining.append((key, payload))
        todo = remaining
    scheduler = scheduler or os.environ.get(SCHEDULER_ENV) or None
    if workers is not None and workers < 1:
        raise InputError(f"workers = {workers!r} must be >= 1")
    if not todo:
        return results
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks) * runs_per_task, initial=len(results) * runs_per_task, desc=desc, unit="run",
                   dynamic_ncols=True, mininterval=0.5, file=__import__("sys").stderr)

    def done(key, value):
        results[key] = value
        if parts is not None:
            atomic_write_text(parts / f"{key}.json", json.dumps(value))
        if bar is not None:
            bar.update(runs_per_task)

    try:
        if scheduler:
            _run_dask(fn, todo, scheduler, done)
        elif (workers or 1) == 1:
            for key, payload in todo:
                done(key, fn(payload))
        else:
            if warmup is not None:
                warmup()  # compile in the parent; forked workers inherit the compiled kernels
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = {pool.submit(fn, payload): key for key, payload in todo}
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
    return results


def _run_dask(fn, todo, scheduler, done):
    try:
        from dask.distributed import Client, as_completed as dask_completed
    except ImportError:  # pragma: no cover - depends on the installation
        raise InputError("--scheduler needs Dask distributed: pip install 'dask[distributed]'") from None
    client = scheduler if not isinstance(scheduler, str) else Client(scheduler)
    owned = isinstance(scheduler, str)
    try:
        futures = client.map(fn, [p for _, p in todo], key=[f"msrubber-{k}" for k, _ in todo], pure=False)
        keys = {f.key: k for f, (k, _) in zip(futures, todo)}
        for fut in dask_completed(futures):
            done(keys[fut.key], fut.result())
    finally:
        if owned:
            client.close()
