"""`myolab.study.*` against `myolab study`: the same results, resumption, and the same results
when the tasks run on Ray."""

import json

import pytest

import myolab
from conftest import cli_json

VOLATILE = {"seconds", "tasks_run", "tasks_loaded"}


def strip(d):
    return {k: v for k, v in d.items() if k not in VOLATILE}


def store(folder):
    return sorted((folder / "store").iterdir())


def test_bluemel_equals_the_cli_and_resumes(tmp_path, capsys):
    cli = cli_json("study", "bluemel", "--out", tmp_path / "cli")
    py = myolab.study.bluemel(tmp_path / "py")
    # progress on Python's stderr, a line per stage: 9 muscles x 10 conditions fitted, then
    # scored in 4 configurations
    err = capsys.readouterr().err
    assert "study bluemel: 90/90 tasks\n" in err and "study bluemel: 360/360 tasks\n" in err, err
    assert strip(py["summary"]) == strip(cli)
    on_disk = json.loads((tmp_path / "cli" / "results.json").read_text())
    assert py["results"] == on_disk["results"]
    assert py["statistics"] == on_disk["statistics"]
    assert py["summary"]["tasks_run"] > 0
    again = myolab.study.bluemel(tmp_path / "py")
    assert again["summary"]["tasks_run"] == 0
    assert again["summary"]["tasks_loaded"] == py["summary"]["tasks_run"]
    assert again["results"] == py["results"]


def test_bluemel_on_ray_equals_the_local_runner_and_resumes(tmp_path, ray_cluster):
    local = myolab.study.bluemel(tmp_path / "local")
    remote = myolab.study.bluemel(tmp_path / "ray", executor="ray")
    assert strip(remote["summary"]) == strip(local["summary"])
    assert remote["results"] == local["results"]
    assert remote["statistics"] == local["statistics"]
    total = local["summary"]["tasks_run"]
    assert remote["summary"]["tasks_run"] == total
    # the driver wrote the store: the same entries, byte for byte, as the local runner's
    a, b = store(tmp_path / "local"), store(tmp_path / "ray")
    assert [p.name for p in a] == [p.name for p in b] and len(a) == total
    assert all(x.read_bytes() == y.read_bytes() for x, y in zip(a, b))
    assert (tmp_path / "ray" / "results.json").read_bytes() == (
        tmp_path / "local" / "results.json"
    ).read_bytes()
    # resumed on Ray: finished tasks are not sent again
    again = myolab.study.bluemel(tmp_path / "ray", executor="ray")
    assert (again["summary"]["tasks_run"], again["summary"]["tasks_loaded"]) == (0, total)
    removed = b[::40]
    for p in removed:
        p.unlink()
    third = myolab.study.bluemel(tmp_path / "ray", executor="ray", chunk=1)
    assert third["summary"]["tasks_run"] == len(removed)
    assert third["results"] == local["results"]


def test_perreault_equals_the_cli_locally_and_on_ray(tmp_path, ray_cluster):
    cli = cli_json("study", "perreault", "--out", tmp_path / "cli")
    on_disk = json.loads((tmp_path / "cli" / "results.json").read_text())
    for name, executor in (("py", None), ("ray", "ray")):
        py = myolab.study.perreault(tmp_path / name, executor=executor)
        assert strip(py["summary"]) == strip(cli), name
        assert py["results"] == on_disk, name


def test_an_unknown_executor_or_chunk_is_refused(tmp_path):
    with pytest.raises(myolab.InputError, match="executor `dask`"):
        myolab.study.bluemel(tmp_path / "x", executor="dask")
    with pytest.raises(myolab.InputError, match="chunk 0"):
        myolab.study.perreault(tmp_path / "y", executor="ray", chunk=0)


def test_an_interrupted_remote_run_keeps_what_came_back_and_raises_as_itself(tmp_path):
    # an executor as the runner sees one, running tasks here: three results, then Ctrl-C
    from myolab import _myolab

    def interrupted(study, context, pending):
        for i, (key, seed, spec) in enumerate(pending[:3]):
            [(k, out)] = _myolab.study_run_tasks(study, context, [(spec, seed)])
            assert k == key
            yield i, k, out
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _myolab.study_bluemel(str(tmp_path / "s"), None, None, interrupted)
    assert len(store(tmp_path / "s")) == 3
    resumed = myolab.study.bluemel(tmp_path / "s")
    assert resumed["summary"]["tasks_loaded"] == 3

    def wrong(study, context, pending):
        yield 0, "fit/Z/iso-40hz", "{}"

    with pytest.raises(myolab.InputError, match="sent back as the result of"):
        _myolab.study_bluemel(str(tmp_path / "w"), None, None, wrong)
