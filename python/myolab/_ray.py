"""What sweeps and studies share on Ray: connecting, sizing chunks, and collecting results as
tasks finish (cancelling the rest when the caller stops early)."""

from __future__ import annotations

from typing import Any, Iterator, List, Tuple

from . import _myolab


def connect(caller: str):
    """The ``ray`` module, connected to a cluster: the one ``ray.init()`` connected to, else
    a local one started now. ``caller`` names the function in the error when Ray is missing."""
    try:
        import ray
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise _myolab.InputError(
            f"{caller}: executor=\"ray\" needs Ray (pip install 'ray[default]')"
        ) from e
    if not ray.is_initialized():
        ray.init()
    return ray


def chunk_size(runs: int, cpus: int) -> int:
    """Items per Ray task: a task costs about a millisecond of scheduling, as much as a short
    run, so items travel in chunks; enough tasks to keep every CPU busy to the end (8 per
    CPU), at most 256 items each so that progress and failures stay fine-grained."""
    return max(1, min(256, -(-runs // (8 * max(1, cpus)))))


def cpus(ray) -> int:
    return int(ray.cluster_resources().get("CPU", 1))


def as_completed(ray, refs: List[Any]) -> Iterator[Tuple[int, Any]]:
    """``(position in refs, result)`` as each task finishes. A task's exception is raised as
    itself (a worker's ``myolab.InputError`` stays one); when the caller stops early (an
    error, an interrupt, a closed generator) the tasks still in flight are cancelled."""
    index = {r: i for i, r in enumerate(refs)}
    waiting = list(refs)
    try:
        while waiting:
            ready, waiting = ray.wait(waiting, num_returns=1, timeout=None)
            for r in ready:
                try:
                    result = ray.get(r)
                except ray.exceptions.RayTaskError as e:
                    raise e.as_instanceof_cause() from None
                yield index[r], result
    finally:
        for r in waiting:
            ray.cancel(r)
