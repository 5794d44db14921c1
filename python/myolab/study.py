"""The papers' studies, as ``myolab study``: each writes its output folder (results.json,
report.md, tables, figures, and ``store/`` with every finished task, so that an interrupted
study resumes where it stopped) and returns its numbers.

``executor=None`` runs the tasks on local threads; ``executor="ray"`` sends the pending ones
as Ray tasks to the cluster ``ray.init()`` connected to (docs/scale-out.md). Either way this
process stores each result as it comes back and writes every output: the workers need no
shared file system, and the results are the same.
"""

from __future__ import annotations

import json
import os
import sys
from typing import Any, Dict, Iterator, List, Optional, Tuple

from . import _myolab, _ray
from . import _warn

__all__ = ["bluemel", "perreault"]


def bluemel(
    out,
    config=None,
    *,
    threads: Optional[int] = None,
    executor: Optional[str] = None,
    chunk: Optional[int] = None,
    progress: bool = True,
) -> Dict[str, Any]:
    """Blümel et al. (2012): muscle-specific against mean parameters, 4 configurations ×
    muscles × 10 conditions, as ``myolab study bluemel``. ``config`` is a study configuration
    TOML file (default: the paper's design on the virtual population, seed 1); ``out`` the
    output folder (a second run resumes from its store). Returns ``{"summary": …,
    "results": …, "statistics": …}``: the summary ``study bluemel --json`` prints, and the
    contents of results.json.

    ``executor``: ``None`` (local threads, ``threads`` of them, default all cores) or
    ``"ray"`` (Ray tasks of ``chunk`` tasks each, default 8 per CPU of the cluster).
    ``progress``: finished tasks per stage on ``sys.stderr`` (a notebook shows it).
    """
    summary, full, warnings = _myolab.study_bluemel(
        os.fspath(out),
        None if config is None else os.fspath(config),
        threads,
        _executor(executor, chunk),
        _Progress("bluemel") if progress else None,
    )
    _warn(warnings)
    out_dict = {"summary": json.loads(summary)}
    out_dict.update(json.loads(full))
    return out_dict


def perreault(
    out,
    config=None,
    *,
    threads: Optional[int] = None,
    executor: Optional[str] = None,
    chunk: Optional[int] = None,
    progress: bool = True,
) -> Dict[str, Any]:
    """Perreault, Heckman & Sandercock: the Hill model's error on a Huxley virtual muscle by
    stimulation rate, perturbation amplitude and bandwidth, natural activation and screening,
    as ``myolab study perreault``. ``config``: seed, perturbation_seed, threshold_percent,
    [muscle] overrides. Returns ``{"summary": …, "results": …}``: the summary ``study
    perreault --json`` prints, and the contents of results.json. ``executor``, ``chunk`` and
    ``progress`` as for :func:`bluemel`.
    """
    summary, results, warnings = _myolab.study_perreault(
        os.fspath(out),
        None if config is None else os.fspath(config),
        threads,
        _executor(executor, chunk),
        _Progress("perreault") if progress else None,
    )
    _warn(warnings)
    return {"summary": json.loads(summary), "results": json.loads(results)}


class _Progress:
    """``study NAME: finished/total tasks`` on ``sys.stderr``, rewritten in place, about a
    hundred times per stage, a line per stage."""

    def __init__(self, name: str):
        self.name = name
        self.shown = (-1, -1)

    def __call__(self, done: int, total: int) -> None:
        step = max(1, total // 100)
        if (done, total) == self.shown or (done % step and done != total):
            return
        self.shown = (done, total)
        sys.stderr.write(f"\rstudy {self.name}: {done}/{total} tasks")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _executor(executor: Optional[str], chunk: Optional[int]):
    if executor is None:
        return None
    if executor == "ray":
        if chunk is not None and (not isinstance(chunk, int) or chunk < 1):
            raise _myolab.InputError(f"study: chunk {chunk!r}: give a positive number of tasks")
        return _RayExecutor(chunk)
    raise _myolab.InputError(f"study: executor `{executor}`: known executors are None and \"ray\"")


def _run_tasks(study: str, context: str, specs: List[Tuple[str, int]]) -> List[Tuple[str, str]]:
    """A Ray worker's part: rebuild and run some of the study's tasks (in Rust, without the
    GIL), and send back each one's key and output (JSON)."""
    return _myolab.study_run_tasks(study, context, specs)


class _RayExecutor:
    """Called by the study's runner with each batch of pending tasks ``(key, seed, spec)``;
    yields ``(index, key, output_json)`` as Ray tasks finish. The context (the study's design,
    with any recordings) is put in the object store once per batch. An interrupt or a
    failure cancels the tasks still in flight; what came back before is already stored."""

    def __init__(self, chunk: Optional[int]):
        self.chunk = chunk

    def __call__(self, study: str, context: str, pending) -> Iterator[Tuple[int, str, str]]:
        ray = _ray.connect("study")
        size = self.chunk or _ray.chunk_size(len(pending), _ray.cpus(ray))
        task = ray.remote(_run_tasks)
        ctx = ray.put(context)
        chunks = [range(i, min(i + size, len(pending))) for i in range(0, len(pending), size)]
        refs = [task.remote(study, ctx, [(pending[i][2], pending[i][1]) for i in c]) for c in chunks]
        for k, outs in _ray.as_completed(ray, refs):
            for i, (key, output) in zip(chunks[k], outs):
                yield i, key, output
