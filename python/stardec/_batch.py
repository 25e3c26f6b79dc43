"""``stardec.batch``: many solids, one task each, on a Dask cluster or local processes.

Each task is the library's own per-model batch step (``stardec::batch::process_model``, what
each worker of ``stardec batch`` does): run the model into ``OUT/NAME/`` and write its record
``OUT/.records/NAME.json``, or, when that record exists, take it back (resume). The driver
gathers the records in model order into ``OUT/batch-0-of-1.jsonl`` — the same lines the CLI
writes (``model``, ``name``, ``status`` "ok" / "failed-verification" / "error", ``error``,
``summary``, ``seconds``, ``resumed``).

A model's error never fails its task (it is the record's ``error``). A task lost with its
worker is retried once (``retries``); a task that still fails is recorded as ``"error"``
in the JSON lines — but gets no ``.records`` file, so the next run tries it again.
"""

from __future__ import annotations

import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from typing import Any, Dict, List, Optional, Sequence, Union

from . import DEFAULTS, _native, model_name

PathLike = Union[str, "os.PathLike[str]"]


def _task(model: str, out: str, opts: Dict[str, Any]) -> str:
    """One model (runs on a worker): its batch record as JSON text."""
    from stardec import _native as native

    return native.batch_model(model, out, opts)


def _lost(model: str, error: BaseException) -> str:
    """The record of a model whose task itself failed (not the model: e.g. its worker died
    twice). Same fields as the library's records."""
    return json.dumps({
        "model": model,
        "name": model_name(model),
        "status": "error",
        "error": f"task failed: {type(error).__name__}: {error}",
        "summary": None,
        "seconds": 0.0,
        "resumed": False,
    })


def _models(paths: Union[PathLike, Sequence[PathLike]]) -> List[str]:
    if isinstance(paths, (str, os.PathLike)):
        return list(_native.list_models(os.fspath(paths)))
    models = sorted({os.fspath(p) for p in paths})
    if not models:
        raise _native.OptionError("invalid option: batch: no models given")
    return models


def batch(
    paths: Union[PathLike, Sequence[PathLike]],
    out: PathLike,
    client: Any = None,
    *,
    jobs: Optional[int] = None,
    retries: int = 1,
    on_record: Any = None,
    **opts: Any,
) -> List[Dict[str, Any]]:
    """Run the pipeline on many models, one result directory ``OUT/NAME/`` and one JSON line
    each (``OUT/batch-0-of-1.jsonl``); resumable: a model whose record
    ``OUT/.records/NAME.json`` exists is not run again (its record comes back with
    ``resumed: true``).

    ``paths``: a directory (every mesh file in it), a list file (one path per line) or a
    sequence of paths. ``client``: a ``dask.distributed.Client`` — one task per model,
    anywhere the client's workers run (they need ``stardec`` installed and ``out`` on a file
    system they share with this process); ``None`` runs ``jobs`` local processes (default:
    the CPU count). ``retries``: times a task lost with its worker is run again (with a
    client). ``on_record(record)`` sees each record as it arrives. ``opts``: the options of
    :func:`stardec.run`.

    Returns the records (dicts) in model order. Never raises for a model's failure.
    """
    unknown = sorted(set(opts) - set(DEFAULTS))
    if unknown:
        raise TypeError(f"unknown option(s) {', '.join(unknown)}")
    models = _models(paths)
    if not models:
        raise _native.OptionError(f"invalid option: {os.fspath(paths)}: no mesh files to process")
    out = os.path.abspath(os.fspath(out))
    os.makedirs(os.path.join(out, ".records"), exist_ok=True)
    models = [os.path.abspath(m) for m in models]
    texts: List[Optional[str]] = [None] * len(models)

    def done(i: int, text: str) -> None:
        texts[i] = text
        if on_record is not None:
            on_record(json.loads(text))

    if client is not None:
        from distributed import as_completed

        # A worker lost while running a task makes the scheduler reschedule it up to its
        # `allowed_failures` times: make that `retries`, for this batch only. (A closure, so
        # that it travels by value: the scheduler need not have stardec installed.)
        def set_allowed_failures(n: int, dask_scheduler: Any = None) -> int:
            previous = dask_scheduler.allowed_failures
            dask_scheduler.allowed_failures = n
            return previous

        try:
            old = client.run_on_scheduler(set_allowed_failures, retries)
        except Exception:  # a scheduler that refuses: keep its own setting
            old = None
        try:
            futures = {}
            stamp = time.time_ns()
            for i, m in enumerate(models):
                f = client.submit(_task, m, out, opts, retries=retries, pure=False,
                                  key=f"stardec-{model_name(m)}-{i}-{stamp}")
                futures[f] = i
            for f in as_completed(list(futures)):
                i = futures[f]
                try:
                    done(i, f.result())
                except Exception as e:  # the task, not the model, failed: record it
                    done(i, _lost(models[i], e))
        finally:
            if old is not None:
                client.run_on_scheduler(set_allowed_failures, old)
    else:
        n = jobs or os.cpu_count() or 1
        # spawn, not fork: a forked child would inherit this process's thread pool state.
        with ProcessPoolExecutor(max_workers=n, mp_context=get_context("spawn")) as ex:
            futures = {ex.submit(_task, m, out, opts): i for i, m in enumerate(models)}
            from concurrent.futures import as_completed as cf_completed

            for f in cf_completed(futures):
                i = futures[f]
                try:
                    done(i, f.result())
                except Exception as e:  # a worker process died: record it, go on
                    done(i, _lost(models[i], e))
    final = [t for t in texts if t is not None]
    _native.batch_write_jsonl(out, final)
    return [json.loads(t) for t in final]
