"""`myolab.osim` against `myolab osim`: the same trace to the last bit and the same summary,
for each OpenSim muscle class; excitation given as text, a number or pairs; located errors."""

import csv

import numpy as np
import pytest

import myolab
from conftest import cli_json

REF = "crates/myolab-core/tests/reference/opensim"
ISOSTEP = "0:0.05,0.1:0.05,0.11:1,0.6:1,0.61:0.05,1:0.05"


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(x) for x in r] for r in rows[1:]])


@pytest.mark.parametrize("muscle", ["thelen", "millard", "degroote"])
def test_trace_and_summary_equal_the_cli(muscle, tmp_path):
    for stem, args, kwargs in (
        ("isostep", ["--excitation", ISOSTEP], {"excitation": ISOSTEP}),
        (
            "sine",
            ["--excitation", "0.5", "--amplitude", "0.02", "--frequency", "1"],
            {"excitation": 0.5, "amplitude": 0.02, "frequency": 1.0},
        ),
    ):
        model = f"{REF}/opensim_{muscle}_{stem}.osim"
        out = tmp_path / f"{muscle}_{stem}.csv"
        cli = cli_json("osim", model, "--length", "0.3", "--duration", "0.3", *args, "--out", out)
        py = myolab.osim(model, length=0.3, duration=0.3, **kwargs)
        names, table = read_csv(out)
        assert py.columns == names
        for j, n in enumerate(names):
            np.testing.assert_array_equal(py[n], table[:, j], err_msg=f"{muscle} {stem} {n}")
        del cli["out"]
        assert py.metadata == cli


def test_excitation_as_pairs_equals_its_text():
    model = f"{REF}/opensim_thelen_isostep.osim"
    pairs = [(0.0, 0.05), (0.1, 0.05), (0.11, 1.0), (0.2, 0.05)]
    a = myolab.osim(model, pairs, length=0.3, duration=0.25)
    b = myolab.osim(model, "0:0.05,0.1:0.05,0.11:1,0.2:0.05", length=0.3, duration=0.25)
    np.testing.assert_array_equal(a["tendon_force_N"], b["tendon_force_N"])
    assert a["excitation"][150] == pytest.approx(1.0 + (0.05 - 1.0) * (0.15 - 0.11) / 0.09)


def test_bad_input_is_located():
    model = f"{REF}/opensim_thelen_isostep.osim"
    with pytest.raises(myolab.InputError, match=r"item 2 \(`0.2:2.0`\): excitation 2 is outside \[0, 1\]"):
        myolab.osim(model, [(0.0, 0.1), (0.2, 2.0)])
    with pytest.raises(myolab.InputError, match="duration 0: must be a positive number of seconds"):
        myolab.osim(model, 0.5, duration=0)
    with pytest.raises(myolab.InputError, match="nope.osim"):
        myolab.osim("nope.osim", 0.5)
