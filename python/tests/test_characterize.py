"""`characterize` and `predict` against `myolab characterize --json` and `myolab predict
--json` on the shipped example recordings (examples/characterize/)."""

import csv

import numpy as np
import pytest

import myolab
from conftest import cli_json

EX = "examples/characterize/"
FIT_ON = [EX + "twitch.csv", EX + "tetanus.csv", EX + "loop-4.csv"]
HELD_OUT = [EX + "loop-2.csv", EX + "loop-6.csv", EX + "isotonic-7N.csv"]


def without_seconds(c):
    c = dict(c)
    c["fit"] = {k: v for k, v in c["fit"].items() if k != "seconds"}
    return c


def test_characterize_and_predict_equal_the_cli(tmp_path):
    muscle = tmp_path / "muscle.toml"
    cli = cli_json("characterize", *FIT_ON, "--out", muscle)
    py = myolab.characterize(FIT_ON)
    text = py.pop("toml")
    assert without_seconds(py) == without_seconds(cli)
    # the muscle file up to its report's timing
    strip = lambda s: [l for l in s.splitlines() if not l.startswith("seconds")]
    assert strip(text) == strip(muscle.read_text())

    saved = tmp_path / "py-muscle.toml"
    saved.write_text(text)
    out = tmp_path / "pred"
    cli_p = cli_json("predict", muscle, *HELD_OUT, "--out", out)
    py_p = myolab.predict(saved, HELD_OUT)
    for a, b in zip(py_p["recordings"], cli_p["recordings"]):
        trace = a.pop("trace")
        assert a == b
        rows = list(csv.DictReader((out / (a["file"].split("/")[-1])).open()))
        cols = ["time_s", "measured_above_rest_N", "predicted_above_rest_N", "activation",
                "measured_force_N", "predicted_force_N"]
        if a["kind"] == "isotonic":
            # predicted against its lever, scored on its shortening (mm), its length beside
            assert a["compared"] == "shortening_mm"
            cols.append("predicted_length_mm")
            assert a["rmse"] < 0.01  # 1.7 times the length noise of 0.005 mm (docs)
        else:
            assert a["compared"] == "force_n"
            assert a["rmse"] < 0.022  # the examples' noise is 0.02 N
        assert set(trace) == set(cols) | {"length_mm"}
        for col in cols:
            np.testing.assert_array_equal(trace[col], [float(r[col]) for r in rows])


def test_a_single_twitch_is_refused_unless_accepted():
    with pytest.raises(myolab.InputError, match="pulse_width_s"):
        myolab.characterize(EX + "twitch.csv")
    c = myolab.characterize(EX + "twitch.csv", accept_poor_fit=True)
    assert c["fit"]["problems"]
    with pytest.raises(myolab.InputError, match="expected first_order or low_pass"):
        myolab.characterize(FIT_ON, activation="second_order")
    with pytest.raises(myolab.InputError, match="expected rk4 or sdirk2"):
        myolab.characterize(FIT_ON, integrator="rodas3")


def test_given_values_equal_the_cli_and_bad_ones_raise(tmp_path):
    passive = EX + "herzog/f49.toml"
    given = {"pe_shape": 5.0, "l_opt_mm": 40.0}
    cli = cli_json(
        "characterize", passive, "--integrator", "sdirk2",
        "--given", "pe_shape=5", "--given", "l_opt_mm=40", "--out", tmp_path / "m.toml",
    )
    py = myolab.characterize(passive, integrator="sdirk2", given=given)
    py.pop("toml")
    assert without_seconds(py) == without_seconds(cli)
    assert [e["name"] for e in py["fit"]["estimates"]] == ["pe_scale"]
    assert {a["name"]: a["value"] for a in py["assumed"] if a["determined_by"] == "given (--given)"} == given
    with pytest.raises(myolab.InputError, match="unknown parameter `bogus`"):
        myolab.characterize(passive, integrator="sdirk2", given={"bogus": 1.0})


def test_the_model_is_chosen_by_name_and_a_wrong_one_raises():
    passive = EX + "herzog/f49.toml"
    with pytest.raises(myolab.InputError, match="model `five_element`: expected two_element, four_element or van_soest_hatze"):
        myolab.characterize(passive, model="five_element")
    # the four-element model's presets are the stick insect's, and its parameters its own
    with pytest.raises(myolab.InputError, match="unknown preset `cat_soleus` for four_element_massless"):
        myolab.characterize(passive, model="four_element", preset="cat_soleus")
    with pytest.raises(myolab.InputError, match="the four_element_massless model's: f_max_mn"):
        myolab.characterize(passive, model="four_element", given={"l_opt_mm": 38.0})


RAT = "../shared/data/reuvers-2025-rat-gm/recordings/"


@pytest.mark.skipif(not __import__("os").path.isdir(RAT), reason="../shared/data/reuvers-2025-rat-gm is absent")
def test_the_labs_model_predicts_as_the_cli_and_characterizes_from_the_labs_files():
    muscle = "examples/van-soest-hatze/rat1-IM.toml"
    ssc = RAT + "SSC/GMe1_SSC_PA01_1_OR.csv"
    cli = cli_json("predict", muscle, ssc, "--column", "force=fGM [N]", "--fmax-n", "15.51")
    py = myolab.predict(muscle, ssc, columns={"force": "fGM [N]"}, fmax_n=15.51)
    trace = py["recordings"][0].pop("trace")
    assert py == cli
    r = cli["recordings"][0]
    assert r["kind"] == "work_loop" and abs(r["rmse_percent_fmax"] - 7.05) < 0.01
    assert set(trace) >= {"measured_force_N", "predicted_force_N"}
    with pytest.raises(myolab.InputError, match="fmax_n"):
        myolab.predict(muscle, ssc, columns={"force": "fGM [N]"}, fmax_n=-1.0)
    # the lab's model characterized from three of its recordings: a report and a muscle file
    # that predict loads (its reader options kept)
    c = myolab.characterize(
        [RAT + "ISOM/GMe1_ISOM05_OR.csv", RAT + "QR/GMe1_QR05_OR.csv", RAT + "SR/GMe1_SR05_OR.csv"],
        model="van_soest_hatze", columns={"force": "fGM [N]"}, accept_poor_fit=True,
    )
    assert c["stages"] and "fmax" in c["parameters"]
    assert '[recordings.columns]' in c["toml"] and 'force = "fGM [N]"' in c["toml"]
