"""Errors are `myolab.InputError` (a ValueError) with the CLI's located message."""

import pytest

import myolab
from conftest import run_cli

BAD = """duration_s = 1
[model]
kind = "two_element"
[model.parameters]
f_max_n = -3
[activation]
kind = "constant"
value = 0.5
[boundary]
kind = "isometric"
length_mm = 65
"""


def test_file_errors_carry_the_cli_message(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(BAD)
    r = run_cli("simulate", p, "--out", tmp_path / "o.csv", check=False)
    assert r.returncode != 0
    cli_message = r.stderr.strip().removeprefix("error: ")
    with pytest.raises(myolab.InputError) as e:
        myolab.simulate(p)
    assert str(e.value) == cli_message
    assert f"{p}:5: [model.parameters] `f_max_n`" in str(e.value)
    assert isinstance(e.value, ValueError)
    assert not (tmp_path / "o.csv").exists()


def test_dict_errors_name_table_and_key():
    exp = {
        "duration_s": 1,
        "model": {"kind": "two_element", "parameters": {"f_max_n": -3}},
        "activation": {"kind": "constant", "value": 0.5},
        "boundary": {"kind": "isometric", "length_mm": 65},
    }
    with pytest.raises(myolab.InputError, match=r"\[model.parameters\] `f_max_n`: parameter `f_max_n` = -3"):
        myolab.simulate(exp)
    with pytest.raises(myolab.InputError, match="unknown field `amplitude`"):
        myolab.simulate({**exp, "boundary": {"kind": "isometric", "amplitude": 1}})


def test_unknown_override_key_is_refused():
    with pytest.raises(myolab.InputError, match="unknown parameter `f_max`"):
        myolab.simulate(
            "examples/cat-soleus-perturbation.toml", overrides={"model.parameters.f_max": 1.0}
        )


def test_missing_files_and_bad_plans(tmp_path):
    with pytest.raises(myolab.InputError, match="nope.csv"):
        myolab.read_recording(tmp_path / "nope.csv")
    plan = tmp_path / "plan.toml"
    plan.write_text('[model]\nkind = "two_element"\n')
    with pytest.raises(myolab.InputError, match=r"no \[fit\] table"):
        myolab.fit(plan)
    with pytest.raises(myolab.InputError, match=r"no \[\[predict\]\] tables"):
        myolab.validate(plan)
