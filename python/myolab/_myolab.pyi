"""Type stubs of the native module (Rust, pyo3). Prefer the wrappers in ``myolab``."""

from typing import Callable, Iterable, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

class InputError(ValueError):
    """Bad input or a run that cannot be carried out; the message names the file, line,
    table, key or trial, as the CLI's."""

def simulate(
    source: str, label: str, base_dir: str, is_json: bool, overrides_json: Optional[str] = None
) -> Tuple[List[str], List[npt.NDArray[np.float64]], str, List[float]]:
    """Run an experiment from TOML text or dict JSON: (column names, arrays, summary JSON,
    stimulus times)."""

def read_text(path: str) -> str:
    """A configuration file's text, read as the CLI reads it."""

def write_trace_csv(path: str, names: List[str], columns: List[npt.NDArray[np.float64]]) -> None:
    """Write a trace as the CLI's trace CSV."""

def read_recording(
    path: str, options_json: str, all_channels: bool
) -> Tuple[List[str], List[npt.NDArray[np.float64]], str]:
    """(column names, arrays, header JSON) of a recording, as `import` reads it."""

def inspect(path: str, options_json: str) -> str:
    """`inspect --json` as JSON text."""

def models() -> str:
    """`models --json` as JSON text."""

def fit(plan_path: str, accept_poor_fit: bool = False) -> Tuple[str, str, str, List[str]]:
    """(report JSON, model JSON, fitted-file TOML, warnings)."""

def validate_plan(
    plan_path: str, model_path: Optional[str] = None, accept_poor_fit: bool = False
) -> Tuple[
    str,
    List[
        Tuple[
            str,
            npt.NDArray[np.float64],
            npt.NDArray[np.float64],
            npt.NDArray[np.float64],
            npt.NDArray[np.float64],
        ]
    ],
    Optional[str],
    List[str],
]:
    """(validation JSON, per trial (name, time, measured, predicted, activation), fitted TOML
    or None, warnings)."""

def rust_simulate_seconds(
    source: str, label: str, base_dir: str, is_json: bool, repeats: int
) -> float:
    """Benchmark support: mean seconds of parsing and running the experiment in Rust alone."""

def screen(
    references: List[str],
    trials: List[str],
    trials_dir: Optional[str],
    threshold: float,
    options_json: str,
) -> str:
    """`screen --json` as JSON text."""

def characterize(
    recordings: List[str],
    options_json: str,
    preset: Optional[str],
    activation: str,
    length_offset_mm: Optional[float] = None,
    accept_poor_fit: bool = False,
    slow_activation: bool = True,
    integrator: str = "rk4",
    given: List[Tuple[str, float]] = ...,
    model: str = "two_element",
) -> Tuple[str, str, List[str]]:
    """(`characterize --json` as JSON text, the muscle file's text, warnings)."""

def predict(
    muscle: str, recordings: List[str], options_json: str, fmax_n: Optional[float] = None
) -> Tuple[str, List[List[npt.NDArray[np.float64]]], List[str]]:
    """(`predict --json` as JSON text, per recording the arrays time, length, measured and
    predicted force above rest, activation, measured and predicted absolute force; warnings)."""

def analyze_isometric(
    inputs: List[str],
    rising: List[float],
    relaxing: Optional[List[float]],
    gear_ratio: float,
    invert_position: bool,
) -> Tuple[str, List[str]]:
    """(`analyze isometric --json` as JSON text, warnings)."""

def analyze_workloop(
    inputs: List[str],
    cycles: str,
    keep: List[int],
    velocity_sign: float,
    cycle_frequency_hz: Optional[float],
    time_correct: bool,
    gear_ratio: float,
    invert_position: bool,
) -> Tuple[str, List[str]]:
    """(`analyze workloop --json` as JSON text, warnings)."""

def study_bluemel(
    out: str,
    config: Optional[str] = None,
    threads: Optional[int] = None,
    executor: Optional[Callable[[str, str, List[Tuple[str, int, str]]], Iterable[Tuple[int, str, str]]]] = None,
    progress: Optional[Callable[[int, int], None]] = None,
) -> Tuple[str, str, List[str]]:
    """(summary JSON, results-and-statistics JSON, warnings) of `study bluemel`; with
    `executor`, each batch of pending tasks `(key, seed, spec)` is handed to it, and it yields
    `(index, key, output_json)` as results arrive; `progress(finished, total)` is called as
    each stage's tasks finish."""

def study_perreault(
    out: str,
    config: Optional[str] = None,
    threads: Optional[int] = None,
    executor: Optional[Callable[[str, str, List[Tuple[str, int, str]]], Iterable[Tuple[int, str, str]]]] = None,
    progress: Optional[Callable[[int, int], None]] = None,
) -> Tuple[str, str, List[str]]:
    """(summary JSON, results JSON, warnings) of `study perreault`; `executor` as for
    `study_bluemel`."""

def osim(
    model: str,
    excitation: str,
    muscle: Optional[str] = None,
    length_m: Optional[float] = None,
    amplitude_m: float = 0.0,
    frequency_hz: float = 1.0,
    duration_s: float = 1.0,
    rate_hz: float = 1000.0,
) -> Tuple[List[str], List[npt.NDArray[np.float64]], str]:
    """(column names, arrays, `osim --json` summary as JSON text without `out`)."""

def compare(
    plans: List[str],
) -> Tuple[str, List[List[npt.NDArray[np.float64]]], List[List[npt.NDArray[np.float64]]], List[str]]:
    """(`compare --json` as JSON text, per plan the predicted force per trial, per trial the
    recording's time, force and length, warnings)."""

def study_run_tasks(study: str, context: str, specs: List[Tuple[str, int]]) -> List[Tuple[str, str]]:
    """A remote worker's part of a study: `(key, output_json)` per `(spec, seed)`."""
