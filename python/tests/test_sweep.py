"""`myolab.sweep`: grid expansion, equality with single runs, and Ray equal to the local runner."""

import numpy as np
import pytest

import myolab
from myolab._sweep import parameter_sets

EXP = "examples/cat-soleus-perturbation.toml"


def test_a_grid_is_every_combination_last_key_fastest():
    sets = parameter_sets({"a": [1, 2], "b": [10, 20, 30]})
    assert sets == [
        {"a": 1, "b": 10}, {"a": 1, "b": 20}, {"a": 1, "b": 30},
        {"a": 2, "b": 10}, {"a": 2, "b": 20}, {"a": 2, "b": 30},
    ]
    assert parameter_sets([{"a": 1}, {"a": 5}]) == [{"a": 1}, {"a": 5}]
    with pytest.raises(myolab.InputError, match="give a list of values"):
        parameter_sets({"a": 1.0})


def test_rows_equal_single_runs():
    grid = {"model.parameters.f_max_n": np.linspace(20.0, 30.0, 3)}
    rows = myolab.sweep(EXP, grid, traces=True, progress=False)
    assert [r["run"] for r in rows] == [0, 1, 2]
    for r, f in zip(rows, grid["model.parameters.f_max_n"]):
        single = myolab.simulate(EXP, overrides={"model.parameters.f_max_n": float(f)})
        assert r["model.parameters.f_max_n"] == f
        assert r["summary"] == single.metadata
        assert r["peak_force"] == single.metadata["peak_force"]
        np.testing.assert_array_equal(r["trace"]["force_N"], single["force_N"])
    # a stronger muscle pulls harder under the same activation and length
    peaks = [r["peak_force"] for r in rows]
    assert peaks[0] < peaks[1] < peaks[2]


def test_chunks_keep_every_cpu_busy():
    from myolab._ray import chunk_size

    assert chunk_size(10_000, 2) == 256
    assert chunk_size(100, 2) == 7
    assert chunk_size(3, 2) == 1


def test_unknown_executor_is_refused():
    with pytest.raises(myolab.InputError, match="executor `dask`"):
        myolab.sweep(EXP, [{"model.parameters.f_max_n": 20.0}], executor="dask")


def test_ray_equals_the_local_runner(ray_cluster):
    sets = [{"model.parameters.f_max_n": f, "activation.value": a}
            for f in (18.0, 26.0) for a in (0.3, 0.9)]
    exp = {
        "name": "isometric sweep",
        "duration_s": 0.5,
        "model": {"kind": "two_element"},
        "activation": {"kind": "constant", "value": 0.5},
        "boundary": {"kind": "isometric", "length_mm": 65.0},
    }
    file_sets = [{"model.parameters.f_max_n": f} for f in (18.0, 22.0, 26.0, 30.0)]
    for e, runs in ((exp, sets), (EXP, file_sets)):
        local = myolab.sweep(e, runs, traces=True, progress=False)
        remote = myolab.sweep(e, runs, traces=True, executor="ray", progress=False)
        # one run per task, and all four in one: the same numbers
        single = myolab.sweep(e, runs, traces=True, executor="ray", chunk=1, progress=False)
        assert len(local) == len(remote) == len(single) == 4
        for a, b in zip(local, single):
            assert a["summary"] == b["summary"]
        for a, b in zip(local, remote):
            assert a["summary"] == b["summary"]
            for col in a["trace"]:
                np.testing.assert_array_equal(a["trace"][col], b["trace"][col])
    with pytest.raises(myolab.InputError, match=r"\[model.parameters\] `f_max_n`"):
        myolab.sweep(exp, [{"model.parameters.f_max_n": -1.0}], executor="ray", progress=False)
