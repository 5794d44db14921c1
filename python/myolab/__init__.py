"""myolab: build, simulate, fit and validate muscle models against recordings.

The same pipeline as the ``myolab`` command-line tool (the Rust crate ``myolab-pipeline``),
called in-process: every function mirrors a command and returns Python objects (dicts,
numpy arrays), never file paths to parse.

Quick start::

    import myolab
    trace = myolab.simulate("examples/cat-soleus-perturbation.toml")
    trace["force_N"].max()
    rec = myolab.read_recording("examples/data/herzog-leonard-2002/figure6-7a.csv", trial="43")
    result = myolab.validate("examples/herzog-leonard-2002.toml")

Errors in the input raise :class:`InputError` (a ``ValueError``) with the message the CLI
prints: it names the file, line, table, key or trial.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _myolab
from ._myolab import InputError

__all__ = [
    "InputError",
    "Trace",
    "Recording",
    "simulate",
    "read_recording",
    "inspect",
    "models",
    "fit",
    "validate",
    "screen",
    "characterize",
    "predict",
    "osim",
    "compare",
    "analyze",
    "sweep",
    "study",
    "__version__",
]

__version__: str = _myolab.__version__

PathLike = Union[str, "os.PathLike[str]"]
Experiment = Union[PathLike, Mapping]


class _Columns(Mapping):
    """A mapping from column names (``"time_s"``, ``"force_mN"``, …) to float64 arrays."""

    def __init__(self, names: List[str], arrays: List[np.ndarray]):
        self._names = list(names)
        self._arrays = dict(zip(self._names, arrays))

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._arrays[name]
        except KeyError:
            raise KeyError(f"no column {name!r} (columns: {', '.join(self._names)})") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    @property
    def columns(self) -> List[str]:
        """The column names, in the CSV's order."""
        return list(self._names)


class Trace(_Columns):
    """A simulated trace: the columns of ``myolab simulate``'s CSV as numpy arrays.

    ``metadata`` is the run's summary (the object ``simulate --json`` prints: model,
    integrator, peak force, integrator statistics, warnings, …); ``stimulus_times_s`` the
    stimuli that drove it.
    """

    def __init__(self, names, arrays, metadata: Dict[str, Any], stimulus_times_s=()):
        super().__init__(names, arrays)
        self.metadata: Dict[str, Any] = metadata
        self.stimulus_times_s = np.asarray(stimulus_times_s, dtype=np.float64)

    def to_csv(self, path: PathLike) -> None:
        """Write the trace as the CLI's trace CSV (whole or not at all)."""
        _myolab.write_trace_csv(os.fspath(path), self._names, [self[n] for n in self._names])

    def __repr__(self) -> str:
        return f"Trace({self.metadata.get('name', '?')!r}, {len(self[self._names[0]])} samples, columns={self._names})"


class Recording(_Columns):
    """A recording's columns in physical units, named as ``myolab import`` names them
    (``time_s``, ``length_mm``, ``force_mN``, ``stimulus``, …)."""

    def __init__(self, names, arrays, header: Dict[str, Any]):
        super().__init__(names, arrays)
        self.format: str = header["format"]
        self.stimulus_times_s = np.asarray(header["stimulus_times_s"], dtype=np.float64)
        self.sample_rate_hz: Optional[float] = header["sample_rate_hz"]
        self.protocol: List[Dict[str, Any]] = header["protocol"]
        self.metadata: Dict[str, str] = header["metadata"]
        self.warnings: List[str] = header["warnings"]

    def __repr__(self) -> str:
        return f"Recording({self.format}, {len(self['time_s'])} samples, columns={self._names})"


def _experiment_source(experiment: Experiment):
    """(source text, label, base folder, is_json) of a path or a dict."""
    if isinstance(experiment, Mapping):
        return json.dumps(experiment), "<experiment dict>", os.getcwd(), True
    path = os.fspath(experiment)
    base = os.path.dirname(path) or "."
    return _myolab.read_text(path), path, base, False


def simulate(experiment: Experiment, overrides: Optional[Mapping[str, Any]] = None) -> Trace:
    """Run one experiment, as ``myolab simulate``.

    ``experiment`` is a path to an experiment TOML file or a dict of the same schema
    (relative paths in a dict are resolved from the working folder). ``overrides`` sets
    dotted keys before the model is built: ``{"model.parameters.f_max_n": 30.0}``.
    """
    src, label, base, is_json = _experiment_source(experiment)
    over = json.dumps(dict(overrides)) if overrides else None
    names, arrays, summary, spikes = _myolab.simulate(src, label, base, is_json, over)
    return Trace(names, arrays, json.loads(summary), spikes)


def osim(
    model: PathLike,
    excitation: Union[float, str, Sequence[Tuple[float, float]]],
    *,
    muscle: Optional[str] = None,
    length: Optional[float] = None,
    amplitude: float = 0.0,
    frequency: float = 1.0,
    duration: float = 1.0,
    rate: float = 1000.0,
) -> Trace:
    """A muscle of an OpenSim ``.osim`` model (Thelen2003, Millard2012Equilibrium,
    DeGrooteFregly2016) under a prescribed muscle-tendon length, as ``myolab osim``: OpenSim's
    units (m, s, N, rad), started in equilibrium as OpenSim's ``equilibrateMuscles`` starts it.

    ``excitation``: a constant, the CLI's text (``"0:0.05,0.1:0.05,0.11:1"``), or ``(time,
    value)`` pairs, joined linearly and held after the last, values in [0, 1]. ``length`` (m):
    the muscle-tendon length, or the mean of ``length + amplitude·sin(2π·frequency·t)``;
    default the optimal fibre along the tendon plus a slack tendon. ``muscle`` is needed when
    the file holds more than one muscle myolab implements.

    Returns a :class:`Trace` with the columns of ``osim --out`` (``time_s``, ``mtu_length_m``,
    …, ``tendon_force_N``) and ``metadata`` the summary ``osim --json`` prints (without
    ``out``).
    """
    if isinstance(excitation, str):
        text = excitation
    elif isinstance(excitation, (int, float)):
        text = repr(float(excitation))
    else:
        # repr of a float is its shortest round-trip text: the CLI parses the same value
        text = ",".join(f"{float(t)!r}:{float(u)!r}" for t, u in excitation)
    names, arrays, summary = _myolab.osim(
        os.fspath(model), text, muscle, length, float(amplitude), float(frequency),
        float(duration), float(rate),
    )
    return Trace(names, arrays, json.loads(summary))


def compare(plans: Sequence[PathLike]) -> Dict[str, Any]:
    """Several plans on the same trials, as ``myolab compare``: the object ``compare --json``
    prints (``trials``; per plan its ``trials`` with ``percent_rms``, ``nrmsd`` and the
    leave-one-trial-out ``loo_percent_rms``, its fitted ``parameters``, ``aic``, ``bic``; and
    ``criteria_comparable``), plus per plan ``predictions`` (trial → predicted force, N) and
    ``recordings`` (trial → ``{"time_s", "force_N", "length_mm"}``) as numpy arrays.
    """
    text, predictions, recordings, warnings = _myolab.compare([os.fspath(p) for p in plans])
    _warn(warnings)
    out = json.loads(text)
    for plan, arrays in zip(out["plans"], predictions):
        plan["predictions"] = dict(zip(out["trials"], arrays))
    out["recordings"] = {
        t: dict(zip(("time_s", "force_N", "length_mm"), arrays))
        for t, arrays in zip(out["trials"], recordings)
    }
    return out


def _options(trial=None, columns=None, units=None, gear_ratio=None, invert_position=False) -> str:
    opts: Dict[str, Any] = {
        "columns": dict(columns or {}),
        "units": dict(units or {}),
        "invert_position": bool(invert_position),
    }
    if trial is not None:
        opts["trial"] = str(trial)
    if gear_ratio is not None:
        opts["gear_ratio"] = float(gear_ratio)
    return json.dumps(opts)


def read_recording(
    path: PathLike,
    *,
    trial: Optional[Union[str, int]] = None,
    columns: Optional[Mapping[str, str]] = None,
    units: Optional[Mapping[str, str]] = None,
    gear_ratio: Optional[float] = None,
    invert_position: bool = False,
    all_channels: bool = False,
) -> Recording:
    """Read a recording (CSV with units in the header, Aurora ``.ddf``, OpenSim ``.sto``), as
    ``myolab import`` reads it: the same options (``--trial``, ``--column role=header`` as
    ``columns={"force": "F43"}``, ``--unit``, ``--gear-ratio``, ``--invert-position``,
    ``--all-channels``) and the same columns."""
    names, arrays, header = _myolab.read_recording(
        os.fspath(path),
        _options(trial, columns, units, gear_ratio, invert_position),
        all_channels,
    )
    return Recording(names, arrays, json.loads(header))


def inspect(
    path: PathLike,
    *,
    trial: Optional[Union[str, int]] = None,
    columns: Optional[Mapping[str, str]] = None,
    units: Optional[Mapping[str, str]] = None,
    gear_ratio: Optional[float] = None,
    invert_position: bool = False,
) -> Dict[str, Any]:
    """Describe a recording: the dict ``myolab inspect --json`` prints."""
    return json.loads(
        _myolab.inspect(os.fspath(path), _options(trial, columns, units, gear_ratio, invert_position))
    )


def models() -> List[Dict[str, Any]]:
    """Every model, its parameters, units, defaults, what each default rests on (``basis``:
    ``measured``, ``derived`` or ``assumed``) and sources (``myolab models --json``). The
    ``parameters`` table holds the first preset's values; ``other_presets`` (two_element only)
    holds each other preset's own table (``name``, ``muscle``, ``parameters``)."""
    return json.loads(_myolab.models())


def _warn(warnings: List[str]) -> None:
    import warnings as _w

    for w in warnings:
        _w.warn(w, stacklevel=3)


def fit(plan: PathLike, accept_poor_fit: bool = False) -> Dict[str, Any]:
    """Fit a plan's ``[fit]`` table, as ``myolab fit``.

    Returns ``{"report": …, "model": {"kind", "parameters"}, "length_offset_mm": …,
    "toml": …}``: the report is the object ``fit --json`` prints; ``toml`` is the text of the
    file ``fit --out`` writes (loadable by :func:`validate` ``model=``). A fit with problems
    (``report["problems"]``: parameters the data do not determine, values on their bounds, no
    convergence) raises :class:`InputError` naming them, unless ``accept_poor_fit``.
    """
    report, model, text, warnings = _myolab.fit(os.fspath(plan), accept_poor_fit)
    _warn(warnings)
    fitted = json.loads(model)
    return {
        "report": json.loads(report),
        "model": fitted["model"],
        "length_offset_mm": fitted["length_offset_mm"],
        "toml": text,
    }


def validate(
    plan: PathLike, model: Optional[PathLike] = None, accept_poor_fit: bool = False
) -> Dict[str, Any]:
    """Fit (or load) the model, obtain activation, predict each ``[[predict]]`` trial and
    score it, as ``myolab validate``.

    ``model`` is a file written by ``myolab fit`` (or :func:`fit`'s ``toml`` saved to a
    file). Returns the object ``validate --json`` prints (``trials`` with percent RMS,
    NRMSD, RMSE, …) plus ``predictions``: per trial, ``time_s``, ``measured_force_N``,
    ``predicted_force_N`` and ``activation`` arrays; and ``fitted_toml`` when the plan's
    ``[fit]`` made the model.
    """
    v, traces, fitted, warnings = _myolab.validate_plan(
        os.fspath(plan), None if model is None else os.fspath(model), accept_poor_fit
    )
    _warn(warnings)
    out = json.loads(v)
    out["predictions"] = {
        trial: {
            "time_s": t,
            "measured_force_N": f,
            "predicted_force_N": p,
            "activation": a,
        }
        for trial, t, f, p, a in traces
    }
    out["fitted_toml"] = fitted
    return out


def screen(
    references: Sequence[PathLike],
    trials: Union[PathLike, Sequence[PathLike], None] = None,
    *,
    trials_dir: Optional[PathLike] = None,
    threshold: float = 20.0,
    columns: Optional[Mapping[str, str]] = None,
    units: Optional[Mapping[str, str]] = None,
    gear_ratio: Optional[float] = None,
    invert_position: bool = False,
) -> Dict[str, Any]:
    """Screen trials as non-negative combinations of reference responses (Perreault et al.
    II.D), as ``myolab screen``: ``trials`` (one path or several) and every recording in
    ``trials_dir`` except the references; ``threshold`` is the percent-RMS acceptance limit
    (the paper's 20 %). Returns the dict ``screen --json`` prints."""
    if trials is None:
        trial_list: List[str] = []
    elif isinstance(trials, (str, os.PathLike)):
        trial_list = [os.fspath(trials)]
    else:
        trial_list = [os.fspath(t) for t in trials]
    return json.loads(
        _myolab.screen(
            [os.fspath(r) for r in references],
            trial_list,
            None if trials_dir is None else os.fspath(trials_dir),
            float(threshold),
            _options(None, columns, units, gear_ratio, invert_position),
        )
    )


def _paths(recordings: Union[PathLike, Sequence[PathLike]]) -> List[str]:
    if isinstance(recordings, (str, os.PathLike)):
        return [os.fspath(recordings)]
    return [os.fspath(r) for r in recordings]


def characterize(
    recordings: Union[PathLike, Sequence[PathLike]],
    *,
    model: str = "two_element",
    preset: Optional[str] = None,
    activation: str = "first_order",
    length_offset_mm: Optional[float] = None,
    accept_poor_fit: bool = False,
    columns: Optional[Mapping[str, str]] = None,
    units: Optional[Mapping[str, str]] = None,
    gear_ratio: Optional[float] = None,
    invert_position: bool = False,
    slow_activation: bool = True,
    integrator: str = "rk4",
    given: Optional[Mapping[str, float]] = None,
) -> Dict[str, Any]:
    """Characterize a muscle from its own recordings, as ``myolab characterize``
    (docs/characterize.md): each recording recognised (twitch, tetanus, work loop, ramp,
    passive, isotonic: fitted against its servo lever), the ``model`` (``"two_element"``, ``"four_element"``: Blümel et al.'s, massless, or ``"van_soest_hatze"``: a lab's van Soest & Bobbert model with Hatze's calcium dynamics, whose result is the report of ``characterize --model van_soest_hatze --json``)
    and the stimulus-driven ``activation`` (``"first_order"`` or ``"low_pass"``) fitted in
    stages, then jointly. ``preset`` defaults to the model's (``cat_soleus``,
    ``stick_insect_A``; ``--preset``; ``models()`` lists the others, e.g.
    ``rat_medial_gastrocnemius``).

    Returns the dict ``characterize --json`` prints (``fit`` with estimates, standard errors
    and correlation; ``stages``; ``recordings`` with their kinds and errors;
    ``determined_by``; ``assumed``; ``warnings``; ``notes``) plus ``toml``: the muscle file's
    text, which :func:`predict` loads once saved. A fit with problems raises
    :class:`InputError` naming them, unless ``accept_poor_fit``. ``slow_activation=False``
    skips the test of a slow second activation component (``--no-slow-activation``);
    ``integrator="sdirk2"`` simulates the recordings with SDIRK2 at 1 ms instead of RK4 at
    0.1 ms (``--integrator sdirk2``: about six times faster, for slow movements only).
    ``given`` maps parameter names to values the lab supplies (``--given NAME=VALUE``, e.g.
    ``{"l_opt_mm": 11.0}``): kept, never fitted, listed in ``assumed`` as given (a given
    ``l_opt_mm`` scales the preset's ``tendon_slack_mm`` with it unless that is given too)."""
    out, text, warnings = _myolab.characterize(
        _paths(recordings),
        _options(None, columns, units, gear_ratio, invert_position),
        preset,
        activation,
        None if length_offset_mm is None else float(length_offset_mm),
        accept_poor_fit,
        slow_activation,
        integrator,
        [(str(k), float(v)) for k, v in (given or {}).items()],
        model,
    )
    _warn(warnings)
    result = json.loads(out)
    result["toml"] = text
    return result


def predict(
    muscle: PathLike,
    recordings: Union[PathLike, Sequence[PathLike]],
    *,
    columns: Optional[Mapping[str, str]] = None,
    units: Optional[Mapping[str, str]] = None,
    gear_ratio: Optional[float] = None,
    invert_position: bool = False,
    fmax_n: Optional[float] = None,
) -> Dict[str, Any]:
    """Predict recordings with a muscle file (one written by ``myolab characterize`` or
    :func:`characterize`'s ``toml``, or a lab's ``van_soest_hatze`` model), each driven by
    its own length and stimulus, as ``myolab predict``.

    Returns the dict ``predict --json`` prints (``recordings``: ``file``, ``kind``,
    ``percent_rms``, ``nrmsd``, ``rmse``, ``rmse_percent_fmax`` and ``window_s``, …) with, per
    recording, ``trace``: ``time_s``, ``length_mm``, ``measured_above_rest_N``,
    ``predicted_above_rest_N``, ``activation``, ``measured_force_N`` and
    ``predicted_force_N`` arrays, and ``predicted_length_mm`` for an isotonic recording (the
    columns of ``predict --out``'s CSV; ``compared`` says what the scores compare).
    ``fmax_n`` (N) is the scale of ``rmse_percent_fmax`` (default: the muscle's F_max)."""
    out, traces, warnings = _myolab.predict(
        os.fspath(muscle),
        _paths(recordings),
        _options(None, columns, units, gear_ratio, invert_position),
        fmax_n,
    )
    _warn(warnings)
    result = json.loads(out)
    names = ("time_s", "length_mm", "measured_above_rest_N", "predicted_above_rest_N", "activation",
             "measured_force_N", "predicted_force_N", "predicted_length_mm")
    for rec, arrays in zip(result["recordings"], traces):
        rec["trace"] = dict(zip(names, arrays))
    return result


from ._sweep import sweep  # noqa: E402
from . import study  # noqa: E402
from . import analyze  # noqa: E402
