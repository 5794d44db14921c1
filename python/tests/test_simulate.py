"""`myolab.simulate` against `myolab simulate`: the same code path, so equal to the bit."""

import csv
import sys

import numpy as np
import pytest

import myolab
from conftest import ROOT, cli_json, run_cli

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

EXAMPLES = [
    "examples/cat-soleus-perturbation.toml",
    "examples/stick-insect-isotonic.toml",
    "examples/stick-insect-from-lever-file.toml",
]


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    return names, data


@pytest.mark.parametrize("example", EXAMPLES)
def test_trace_and_summary_equal_the_cli(example, tmp_path):
    cli_csv = tmp_path / "cli.csv"
    summary = cli_json("simulate", example, "--out", cli_csv)
    trace = myolab.simulate(example)
    py_csv = tmp_path / "py.csv"
    trace.to_csv(py_csv)
    assert py_csv.read_bytes() == cli_csv.read_bytes()
    names, data = read_csv(cli_csv)
    assert trace.columns == names
    for k, name in enumerate(names):
        assert trace[name].dtype == np.float64
        np.testing.assert_array_equal(trace[name], data[:, k])
    assert trace.metadata == summary


def test_a_dict_runs_as_its_file():
    path = ROOT / "examples/cat-soleus-perturbation.toml"
    with open(path, "rb") as f:
        as_dict = tomllib.load(f)
    a, b = myolab.simulate(path), myolab.simulate(as_dict)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name])


def test_overrides_equal_an_edited_file(tmp_path):
    src = (ROOT / "examples/cat-soleus-perturbation.toml").read_text()
    assert "[model]" in src
    edited = tmp_path / "edited.toml"
    # the example has no [model.parameters] table: add one with the override
    edited.write_text(src.replace("[model]\n", "[model.parameters]\nf_max_n = 31.5\n\n[model]\n", 1))
    cli_csv = tmp_path / "cli.csv"
    run_cli("simulate", edited, "--out", cli_csv)
    trace = myolab.simulate(
        "examples/cat-soleus-perturbation.toml", overrides={"model.parameters.f_max_n": 31.5}
    )
    py_csv = tmp_path / "py.csv"
    trace.to_csv(py_csv)
    assert py_csv.read_bytes() == cli_csv.read_bytes()
    base = myolab.simulate("examples/cat-soleus-perturbation.toml")
    assert trace.metadata["peak_force"] != base.metadata["peak_force"]


def test_mapping_interface():
    t = myolab.simulate("examples/cat-soleus-perturbation.toml")
    assert "time_s" in t and "force_N" in t
    assert list(t) == t.columns
    assert len(t) == len(t.columns)
    with pytest.raises(KeyError, match="no column 'force_mN'"):
        t["force_mN"]
