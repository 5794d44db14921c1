"""Lever-file analyses, as ``myolab analyze`` (docs/analysis.md): twitch and tetanus kinetics
and work loops, with workloopR 1.1.4's definitions and time base."""

import json
import os
from typing import Any, Dict, Optional, Sequence, Union

from . import _myolab, _warn

PathLike = Union[str, "os.PathLike[str]"]

__all__ = ["isometric", "workloop"]


def _inputs(inputs: Union[PathLike, Sequence[PathLike]]):
    if isinstance(inputs, (str, os.PathLike)):
        return [os.fspath(inputs)]
    return [os.fspath(p) for p in inputs]


def _keep(keep: Union[str, Sequence[int]]):
    """``"2:4"``, ``"2,3,4"`` or a sequence of cycle numbers (from 1)."""
    if isinstance(keep, str):
        text = keep
        try:
            if ":" in text:
                a, b = (int(x) for x in text.split(":", 1))
                cycles = list(range(a, b + 1))
            else:
                cycles = [int(x) for x in text.split(",")]
        except ValueError:
            cycles = []
    else:
        text = str(list(keep))
        cycles = [int(c) for c in keep]
    if not cycles or min(cycles) < 1:
        raise _myolab.InputError(
            f"keep `{text}`: give a range `2:4` or a list `2,3,4` of cycle numbers (from 1)"
        )
    return cycles


def isometric(
    inputs: Union[PathLike, Sequence[PathLike]],
    *,
    rising: Sequence[float] = (10.0, 90.0),
    relaxing: Optional[Sequence[float]] = None,
    gear_ratio: float = 1.0,
    invert_position: bool = False,
) -> Dict[str, Any]:
    """Twitch or tetanus kinetics of each recording (files or folders of them), as
    ``myolab analyze isometric``: stimulus, peak, time to peak, the ``rising`` and
    ``relaxing`` set points (percent of the force rise; ``relaxing=None`` gives 90, 50 for a
    twitch and none for a tetanus). Returns the dict ``--json`` prints: one file's result, or
    ``{"files": [...]}``."""
    out, warnings = _myolab.analyze_isometric(
        _inputs(inputs),
        [float(x) for x in rising],
        None if relaxing is None else [float(x) for x in relaxing],
        float(gear_ratio),
        bool(invert_position),
    )
    _warn(warnings)
    return json.loads(out)


def workloop(
    inputs: Union[PathLike, Sequence[PathLike]],
    *,
    cycles: str = "lo",
    keep: Union[str, Sequence[int]] = "4:6",
    velocity_sign: float = -1.0,
    cycle_frequency: Optional[float] = None,
    time_correct: bool = False,
    gear_ratio: float = 1.0,
    invert_position: bool = False,
) -> Dict[str, Any]:
    """Work and net power per cycle of work-loop recordings (files or folders of them), as
    ``myolab analyze workloop``: ``cycles`` ``"lo"`` (L0 to L0), ``"p2p"`` or ``"t2t"``;
    ``keep`` the cycles kept (workloopR's default 4 to 6); ``velocity_sign`` workloopR's M;
    ``cycle_frequency`` (Hz) where the protocol has no ``Sine Wave``; ``time_correct``
    removes the linear drift over the batch (by modification time). Returns the dict
    ``--json`` prints: one file's result, or ``{"files": [...], "summary": [...]}``."""
    if cycle_frequency is not None and not (cycle_frequency > 0 and cycle_frequency < float("inf")):
        raise _myolab.InputError(f"cycle_frequency {cycle_frequency}: must be finite and > 0")
    out, warnings = _myolab.analyze_workloop(
        _inputs(inputs),
        cycles,
        _keep(keep),
        float(velocity_sign),
        None if cycle_frequency is None else float(cycle_frequency),
        bool(time_correct),
        float(gear_ratio),
        bool(invert_position),
    )
    _warn(warnings)
    return json.loads(out)
