"""``myolab.sweep``: one experiment over a grid or a list of parameter sets, run locally
(threads; the native call releases the GIL) or as Ray tasks.

Each run is fully determined by the experiment's text and its overrides (seeds are keys of
the experiment), so a run gives the same numbers wherever it runs: the local runner and Ray
agree to the last bit. What a Ray worker receives is the experiment's text, the folder its
relative paths are resolved from, and the overrides; the results travel back to the driver,
so no shared file system is needed unless the experiment reads input files (a stimulus or
length file), which the workers must then be able to read at the same path.
"""

from __future__ import annotations

import itertools
import json
import os
import sys
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Dict, List, Optional, Sequence, Union

from . import _myolab, _ray


def parameter_sets(parameters: Union[Mapping, Sequence[Mapping]]) -> List[Dict[str, Any]]:
    """The runs of a sweep: a dict of dotted key → list of values is a grid (every
    combination, the last key varying fastest); a list of dicts is taken as it is."""
    if isinstance(parameters, Mapping):
        keys = list(parameters)
        for k in keys:
            v = parameters[k]
            if isinstance(v, (str, bytes)) or not hasattr(v, "__iter__"):
                raise _myolab.InputError(
                    f"sweep: parameter `{k}`: give a list of values (a grid), found {v!r}"
                )
        values = [list(parameters[k]) for k in keys]
        return [dict(zip(keys, combo)) for combo in itertools.product(*values)]
    sets = [dict(p) for p in parameters]
    for i, p in enumerate(sets):
        if not p:
            raise _myolab.InputError(f"sweep: parameter set {i} is empty")
    return sets


def _run_one(src: str, label: str, base: str, is_json: bool, over: str, traces: bool):
    """One run: the Ray task and the local thread's work. Returns plain, picklable data."""
    names, arrays, summary, spikes = _myolab.simulate(src, label, base, is_json, over)
    if not traces:
        names, arrays = None, None
    return names, arrays, summary, spikes


def _plain(v: Any) -> Any:
    """numpy scalars (a grid from ``np.linspace``) as Python numbers, for JSON."""
    return v.item() if hasattr(v, "item") and not isinstance(v, (list, dict)) else v


class _Progress:
    def __init__(self, total: int, show: bool):
        self.total, self.done, self.show = total, 0, show and total > 1

    def step(self) -> None:
        self.done += 1
        if self.show and (self.done == self.total or self.done % max(1, self.total // 100) == 0):
            sys.stderr.write(f"\rsweep: {self.done}/{self.total} runs")
            if self.done == self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()


def sweep(
    experiment,
    parameters: Union[Mapping, Sequence[Mapping]],
    *,
    executor: Optional[str] = None,
    traces: bool = False,
    threads: Optional[int] = None,
    chunk: Optional[int] = None,
    progress: bool = True,
) -> List[Dict[str, Any]]:
    """Run ``experiment`` (a path or a dict, as :func:`myolab.simulate`) once per parameter
    set and return one row per run, in run order.

    ``parameters``: ``{"model.parameters.f_max_n": [20, 25, 30], "activation.value": [0.5,
    1.0]}`` (a grid, 6 runs) or ``[{"model.parameters.f_max_n": 20}, …]`` (a list).

    Each row: ``run`` (its index), the overridden keys and values, the summary's scalars
    (``peak_force``, ``peak_force_time_s``, ``force_column``, ``samples``, ``steps``,
    ``stimulus_count``), ``warnings``, the whole ``summary`` and, with ``traces=True``, the
    run's :class:`myolab.Trace` as ``trace``. ``pandas.DataFrame(rows)`` makes a table.

    ``executor=None`` runs on local threads (``threads``, default all cores);
    ``executor="ray"`` sends each run as a Ray task to the cluster ``ray.init()`` connected
    to (started locally if it was not called), ``chunk`` runs per task (default: 8 tasks
    per CPU of the cluster, at most 256 runs each). Neither changes a number.
    """
    from . import Trace, _experiment_source

    sets = parameter_sets(parameters)
    src, label, base, is_json = _experiment_source(experiment)
    base = os.path.abspath(base)
    overs = [json.dumps({k: _plain(v) for k, v in p.items()}) for p in sets]
    bar = _Progress(len(sets), progress)
    if executor is None:
        workers = threads or os.cpu_count() or 1
        with ThreadPoolExecutor(max_workers=workers) as pool:
            futures = [pool.submit(_run_one, src, label, base, is_json, o, traces) for o in overs]
            results = []
            for f in futures:
                results.append(f.result())
                bar.step()
    elif executor == "ray":
        results = _run_on_ray(src, label, base, is_json, overs, traces, bar, chunk)
    else:
        raise _myolab.InputError(f"sweep: executor `{executor}`: known executors are None and \"ray\"")
    rows = []
    for i, (p, (names, arrays, summary, spikes)) in enumerate(zip(sets, results)):
        s = json.loads(summary)
        row: Dict[str, Any] = {"run": i}
        row.update(p)
        row.update(
            peak_force=s["peak_force"],
            peak_force_time_s=s["peak_force_time_s"],
            force_column=s["force_column"],
            samples=s["samples"],
            steps=s["stats"]["steps"],
            stimulus_count=s["stimulus_count"],
            warnings=s["warnings"],
            summary=s,
        )
        if traces:
            row["trace"] = Trace(names, arrays, s, spikes)
        rows.append(row)
    return rows


def _run_chunk(src: str, label: str, base: str, is_json: bool, overs: List[str], traces: bool):
    """Several runs in one Ray task (see :func:`myolab._ray.chunk_size`)."""
    return [_run_one(src, label, base, is_json, o, traces) for o in overs]


def _run_on_ray(src, label, base, is_json, overs, traces, bar, chunk=None):
    ray = _ray.connect("sweep")
    size = chunk or _ray.chunk_size(len(overs), _ray.cpus(ray))
    task = ray.remote(_run_chunk)
    # the experiment text is put in the object store once, not once per task
    src_ref = ray.put(src)
    chunks = [overs[i : i + size] for i in range(0, len(overs), size)]
    refs = [task.remote(src_ref, label, base, is_json, c, traces) for c in chunks]
    results: List[Any] = [None] * len(refs)
    for i, out in _ray.as_completed(ray, refs):
        results[i] = out
        for _ in chunks[i]:
            bar.step()
    return [x for chunk_results in results for x in chunk_results]
