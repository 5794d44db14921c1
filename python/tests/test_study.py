"""`myolab.study.bluemel` against `myolab study bluemel`: the same results, and resumption."""

import json

import myolab
from conftest import cli_json

VOLATILE = {"seconds", "tasks_run", "tasks_loaded"}


def test_bluemel_equals_the_cli_and_resumes(tmp_path):
    cli = cli_json("study", "bluemel", "--out", tmp_path / "cli")
    py = myolab.study.bluemel(tmp_path / "py")
    strip = lambda d: {k: v for k, v in d.items() if k not in VOLATILE}
    assert strip(py["summary"]) == strip(cli)
    on_disk = json.loads((tmp_path / "cli" / "results.json").read_text())
    assert py["results"] == on_disk["results"]
    assert py["statistics"] == on_disk["statistics"]
    assert py["summary"]["tasks_run"] > 0
    again = myolab.study.bluemel(tmp_path / "py")
    assert again["summary"]["tasks_run"] == 0
    assert again["summary"]["tasks_loaded"] == py["summary"]["tasks_run"]
    assert again["results"] == py["results"]


def test_perreault_equals_the_cli(tmp_path):
    cli = cli_json("study", "perreault", "--out", tmp_path / "cli")
    py = myolab.study.perreault(tmp_path / "py")
    strip = lambda d: {k: v for k, v in d.items() if k not in VOLATILE}
    assert strip(py["summary"]) == strip(cli)
    on_disk = json.loads((tmp_path / "cli" / "results.json").read_text())
    assert py["results"] == on_disk
