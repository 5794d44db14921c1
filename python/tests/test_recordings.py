"""`read_recording`, `inspect` and `models` against `import`, `inspect --json`, `models --json`."""

import csv

import numpy as np
import pytest

import myolab
from conftest import cli_json, run_cli

RECORDINGS = [
    ("examples/data/lever-100hz.ddf", {}),
    ("examples/data/work-loop-protocol.ddf", {}),
    ("data/herzog-leonard-2002/figure6-7a.csv", {"trial": "45"}),
    ("examples/data/stretch-3mm-per-s.csv", {}),
]


def cli_args(opts):
    return [x for k, v in opts.items() for x in (f"--{k}", v)]


@pytest.mark.parametrize("path,opts", RECORDINGS)
def test_columns_equal_import(path, opts, tmp_path):
    out = tmp_path / "imported.csv"
    run_cli("import", path, "--out", out, *cli_args(opts))
    rows = [r for r in csv.reader(out.open()) if r and not r[0].startswith("#")]
    names, data = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
    rec = myolab.read_recording(path, **opts)
    assert rec.columns == names
    for k, n in enumerate(names):
        np.testing.assert_array_equal(rec[n], data[:, k])
    report = cli_json("inspect", path, *cli_args(opts))
    np.testing.assert_array_equal(rec.stimulus_times_s, report["stimulus_times_s"])
    assert rec.sample_rate_hz == report["sample_rate_hz"]
    assert rec.protocol == report["protocol"]


@pytest.mark.parametrize("path,opts", RECORDINGS)
def test_inspect_equals_the_cli(path, opts):
    assert myolab.inspect(path, **opts) == cli_json("inspect", path, *cli_args(opts))


def test_options_reach_the_reader():
    plain = myolab.read_recording("examples/data/lever-100hz.ddf")
    geared = myolab.read_recording("examples/data/lever-100hz.ddf", gear_ratio=2.0, invert_position=True)
    np.testing.assert_allclose(geared["force_mN"], 2.0 * plain["force_mN"], rtol=1e-15)
    np.testing.assert_allclose(geared["length_mm"], -plain["length_mm"] / 2.0, rtol=1e-15)
    every = myolab.read_recording("examples/data/lever-100hz.ddf", all_channels=True)
    assert set(plain.columns) <= set(every.columns)


def test_models_equal_the_cli():
    assert myolab.models() == cli_json("models")


def test_screen_equals_the_cli():
    refs = [f"examples/screening/references/ref-{r}hz.csv" for r in (10, 20, 30)]
    cli = cli_json("screen", *[x for r in refs for x in ("--reference", r)],
                   "--trials", "examples/screening/trials")
    py = myolab.screen(refs, trials_dir="examples/screening/trials")
    py["references"] = [str(r) for r in py["references"]]
    assert py == cli
    one = myolab.screen(refs, "examples/screening/trials/steady-25hz.csv", threshold=5.0)
    assert [t["trial"] for t in one["trials"]] == ["steady-25hz.csv"]
    with pytest.raises(myolab.InputError, match="`threshold` = -1"):
        myolab.screen(refs, "examples/screening/trials/steady-25hz.csv", threshold=-1.0)
