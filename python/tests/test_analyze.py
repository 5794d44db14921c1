"""`analyze.isometric` and `analyze.workloop` against `myolab analyze … --json` on shipped
recordings (an Aurora lever file and the simulated lever recordings of
examples/characterize/)."""

import pytest

import myolab
from conftest import cli_json

LEVER = "examples/data/lever-100hz.ddf"
TWITCH = "examples/characterize/twitch.csv"
LOOPS = ["examples/characterize/loop-2.csv", "examples/characterize/loop-4.csv"]


def test_isometric_equals_the_cli():
    assert myolab.analyze.isometric(LEVER) == cli_json("analyze", "isometric", LEVER)
    assert myolab.analyze.isometric(
        [LEVER, TWITCH], rising=[20, 80], relaxing=[90, 50]
    ) == cli_json(
        "analyze", "isometric", LEVER, TWITCH, "--rising", "20,80", "--relaxing", "90,50"
    )


def test_workloop_batch_equals_the_cli():
    args = ["--cycle-frequency", "5", "--keep", "1:2", "--time-correct"]
    cli = cli_json("analyze", "workloop", *LOOPS, *args)
    py = myolab.analyze.workloop(LOOPS, cycle_frequency=5, keep=[1, 2], time_correct=True)
    assert py == cli
    assert [s["file"] for s in py["summary"]] == ["loop-2.csv", "loop-4.csv"]
    assert "time_corrected_work_J" in py["summary"][0]
    one = myolab.analyze.workloop(LOOPS[0], cycle_frequency=5, keep="1:2", cycles="p2p")
    assert one == cli_json(
        "analyze", "workloop", LOOPS[0], "--cycle-frequency", "5", "--keep", "1:2",
        "--cycles", "p2p",
    )


def test_bad_options_raise_input_error():
    with pytest.raises(myolab.InputError, match="one of lo, p2p, t2t"):
        myolab.analyze.workloop(LOOPS, cycles="middle", cycle_frequency=5)
    with pytest.raises(myolab.InputError, match="cycle numbers"):
        myolab.analyze.workloop(LOOPS, keep="0:2", cycle_frequency=5)
    with pytest.raises(myolab.InputError, match="must be finite and > 0"):
        myolab.analyze.workloop(LOOPS, cycle_frequency=-1)
