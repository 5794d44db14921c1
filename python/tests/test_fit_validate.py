"""`fit` and `validate` against `myolab fit --json` and `myolab validate --json` on the shipped
Herzog & Leonard plan."""

import csv

import numpy as np

import myolab
from conftest import cli_json

PLAN = "examples/herzog-leonard-2002.toml"


def without_seconds(report):
    return {k: v for k, v in report.items() if k != "seconds"}


def test_fit_equals_the_cli(tmp_path):
    cli = cli_json("fit", PLAN, "--out", tmp_path / "fitted.toml")
    py = myolab.fit(PLAN)
    assert without_seconds(py["report"]) == without_seconds(cli)
    assert py["toml"].split("[fit]")[0] == (tmp_path / "fitted.toml").read_text().split("[fit]")[0]
    est = {e["name"]: e["value"] for e in py["report"]["estimates"]}
    assert py["model"]["parameters"]["f_max_n"] == est["f_max_n"]
    assert py["length_offset_mm"] == est["length_offset_mm"]


def test_validate_equals_the_cli(tmp_path):
    out = tmp_path / "v"
    cli = cli_json("validate", PLAN, "--out", out)
    py = myolab.validate(PLAN)
    assert py["trials"] == cli["trials"]
    assert py["length_offset_mm"] == cli["length_offset_mm"]
    assert without_seconds(py["fit"]) == without_seconds(cli["fit"])
    for t in cli["trials"]:
        rows = list(csv.DictReader((out / f"{t['name']}.csv").open()))
        p = py["predictions"][t["name"]]
        for col, key in [
            ("time_s", "time_s"),
            ("measured_force_N", "measured_force_N"),
            ("predicted_force_N", "predicted_force_N"),
            ("activation", "activation"),
        ]:
            np.testing.assert_array_equal(p[key], [float(r[col]) for r in rows])


def test_validate_with_a_fitted_file(tmp_path):
    fitted = tmp_path / "fitted.toml"
    fitted.write_text(myolab.fit(PLAN)["toml"])
    a = myolab.validate(PLAN, model=fitted)
    b = cli_json("validate", PLAN, "--out", tmp_path / "v", "--model", fitted)
    assert a["trials"] == b["trials"]
    assert a["fit"] is None and a["fitted_toml"] is None


def test_a_poor_fit_raises_unless_accepted(tmp_path):
    from conftest import ROOT

    text = (ROOT / PLAN).read_text()
    head, predict = text[: text.index("[fit]")], text[text.index("[[predict]]") :]
    plan = tmp_path / "poor.toml"
    plan.write_text(
        (
            head
            + '[fit]\nparameter = [\n  { name = "f_max_n", positive = true },\n'
            + '  { name = "v_max_lopt_per_s", positive = true },\n]\n\n'
            + '[[fit.window]]\ntrial = "F43"\nstart_s = 2.5\nend_s = 10.0\nkind = "steady"\n'
            + 'activation = 1.0\nvelocity = "zero"\nevery = 5\n\n'
            + predict
        ).replace("../data/", f"{ROOT}/data/")
    )
    import pytest

    with pytest.raises(myolab.InputError, match="`v_max_lopt_per_s`.*shortening at several known speeds"):
        myolab.fit(plan)
    with pytest.raises(myolab.InputError, match="the fit cannot be trusted"):
        myolab.validate(plan)
    r = myolab.fit(plan, accept_poor_fit=True)
    assert [p["parameter"] for p in r["report"]["problems"]] == ["v_max_lopt_per_s"]
    v = myolab.validate(plan, accept_poor_fit=True)
    assert v["fit"]["problems"] == r["report"]["problems"]
