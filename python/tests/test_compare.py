"""`myolab.compare` against `myolab compare --json`: the same numbers, plus the arrays."""

import numpy as np
import pytest

import myolab
from conftest import cli_json

PLAN = "examples/herzog-leonard-2002.toml"
VARIANT = "examples/plans/herzog-pe-shape-fixed.toml"


def test_compare_equals_the_cli():
    cli = cli_json("compare", PLAN, VARIANT)
    py = myolab.compare([PLAN, VARIANT])
    plans = [{k: v for k, v in p.items() if k != "predictions"} for p in py["plans"]]
    assert plans == cli["plans"]
    assert py["trials"] == cli["trials"] == ["F43", "F44", "F45", "F47", "F49", "F50"]
    assert py["criteria_comparable"] is True
    rec = py["recordings"]["F50"]
    for p in py["plans"]:
        pred = p["predictions"]["F50"]
        assert pred.shape == rec["force_N"].shape == rec["time_s"].shape
        # the percent RMS error is the prediction's against the recording (Perreault eq. 2)
        e = 100 * np.sqrt(np.mean((pred - rec["force_N"]) ** 2) / np.mean(rec["force_N"] ** 2))
        f50 = next(t for t in p["trials"] if t["trial"] == "F50")
        assert e == pytest.approx(f50["percent_rms"], rel=1e-9)


def test_one_plan_is_refused():
    with pytest.raises(myolab.InputError, match="at least two plans"):
        myolab.compare([PLAN])
