"""The papers' studies, as ``myolab study``: each writes its output folder (results.json,
report.md, tables, figures, and ``store/`` with every finished task, so that an interrupted
study resumes where it stopped) and returns its numbers.

Only the local runner (threads) runs studies so far; running their tasks on Ray is not built
yet (docs/scale-out.md).
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Optional

from . import _myolab
from . import _warn

__all__ = ["bluemel", "perreault"]


def bluemel(out, config=None, *, threads: Optional[int] = None) -> Dict[str, Any]:
    """Blümel et al. (2012): muscle-specific against mean parameters, 4 configurations ×
    muscles × 10 conditions, as ``myolab study bluemel``. ``config`` is a study configuration
    TOML file (default: the paper's design on the virtual population, seed 1); ``out`` the
    output folder (a second run resumes from its store). Returns ``{"summary": …,
    "results": …, "statistics": …}``: the summary ``study bluemel --json`` prints, and the
    contents of results.json.
    """
    summary, full, warnings = _myolab.study_bluemel(
        os.fspath(out), None if config is None else os.fspath(config), threads
    )
    _warn(warnings)
    out_dict = {"summary": json.loads(summary)}
    out_dict.update(json.loads(full))
    return out_dict


def perreault(out, config=None, *, threads: Optional[int] = None) -> Dict[str, Any]:
    """Perreault, Heckman & Sandercock: the Hill model's error on a Huxley virtual muscle by
    stimulation rate, perturbation amplitude and bandwidth, natural activation and screening,
    as ``myolab study perreault``. ``config``: seed, perturbation_seed, threshold_percent,
    [muscle] overrides. Returns ``{"summary": …, "results": …}``: the summary ``study
    perreault --json`` prints, and the contents of results.json.
    """
    summary, results, warnings = _myolab.study_perreault(
        os.fspath(out), None if config is None else os.fspath(config), threads
    )
    _warn(warnings)
    return {"summary": json.loads(summary), "results": json.loads(results)}
