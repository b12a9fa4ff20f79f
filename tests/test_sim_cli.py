"""``icr-regrasp simulate``: exit 0 held, 1 dropped, 2 bad input (one line, nothing written)."""

import json

import pytest

import icr_regrasp as ir
from icr_regrasp.cli import main
from icr_regrasp.testing import planar_hand

SQUARE_PLAN = {"format": "icr-regrasp-plan/1", "perimeter": 4.0, "half_angle_deg": 20.0,
               "objective": "fewest", "start": {"1": 1.5, "2": 3.5}, "goal": {"u": 1.5, "w": 3.5},
               "robustness": None, "steps": []}


@pytest.fixture
def files(tmp_path):
    (tmp_path / "square.csv").write_text("0,0\n1,0\n1,1\n0,1\n")
    (tmp_path / "plan.json").write_text(json.dumps(SQUARE_PLAN))
    (tmp_path / "other.json").write_text(json.dumps(dict(SQUARE_PLAN, perimeter=5.0)))
    square = ir.Polygon([[0, 0], [1, 0], [1, 1], [0, 1]])
    ir.Hand({1: [(0.0, 2.0)]}).to_json(tmp_path / "arcs_hand.json")
    planar_hand(square).to_json(tmp_path / "hand.json")
    (tmp_path / "hand_plan.json").write_text(json.dumps(dict(
        SQUARE_PLAN, start={"1": 0.5, "2": 2.5}, goal={"u": 0.5, "w": 2.5})))
    return tmp_path


def _run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as err:
        code = err.code
    out, err = capsys.readouterr()
    return code, out, err


def test_held_exits_0_and_writes_its_files(files, capsys):
    out_csv, traj, gif = files / "m.csv", files / "t.json", files / "v.gif"
    code, out, err = _run(capsys, "simulate", files / "plan.json", files / "square.csv",
                          "--support", "vertical", "--csv", out_csv, "--trajectory", traj,
                          "--video", gif, "--no-disturb")
    assert code == 0, err
    assert out.startswith("held") and "closed loop" in out
    assert out_csv.read_text().startswith("trial,seed,verdict,index,kind")
    assert json.loads(traj.read_text())["rows"] and gif.stat().st_size > 0


def test_dropped_exits_1(files, capsys):
    code, out, _ = _run(capsys, "simulate", files / "plan.json", files / "square.csv",
                        "--support", "vertical", "--squeeze", "0.5", "--no-disturb")
    assert code == 1 and out.startswith("dropped")


def test_trials_with_noise(files, capsys):
    code, out, _ = _run(capsys, "simulate", files / "plan.json", files / "square.csv",
                        "--noise", "1e-3", "--trials", "2", "--seed", "4", "--no-disturb",
                        "--squeeze", "0.5", "--open-loop")
    assert code == 0 and "2 of 2 trials held" in out and "seeds 4..5" in out and "open loop" in out


@pytest.mark.parametrize("extra, message", [
    (["--squeeze", "nan"], "--squeeze must be a finite positive number, got nan"),
    (["--squeeze", "-1"], "--squeeze must be a finite positive number, got -1"),
    (["--noise", "-0.1"], "--noise must be a finite number >= 0, got -0.1"),
    (["--mu", "inf"], "--mu must be a finite positive number, got inf"),
    (["--video", "{d}/v.avi"], "--video needs a .gif or .mp4 file name, got '{d}/v.avi'"),
    (["--trajectory", "{d}/t.txt"], "--trajectory needs a .csv or .json file name, got '{d}/t.txt'"),
    (["--hand", "{d}/arcs_hand.json"], "an arcs hand (reach arcs, no links) cannot be simulated"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(files, capsys, extra, message):
    extra = [e.format(d=files) for e in extra]
    csv = files / "never.csv"
    code, out, err = _run(capsys, "simulate", files / "plan.json", files / "square.csv",
                          "--csv", csv, *extra)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"icr-regrasp: error: {message.format(d=files)}")
    assert not csv.exists()


def test_a_plan_for_another_shape_is_refused(files, capsys):
    csv = files / "never.csv"
    code, out, err = _run(capsys, "simulate", files / "other.json", files / "square.csv", "--csv", csv)
    assert code == 2 and not csv.exists()
    assert err == ("icr-regrasp: error: the plan was made for a shape of perimeter 5, not for 'square' "
                   "(perimeter 4)\n")


def test_bad_options_from_argparse(files, capsys):
    code, _, err = _run(capsys, "simulate", files / "plan.json", files / "square.csv",
                        "--support", "wall")
    assert code == 2 and "invalid choice: 'wall'" in err
    code, _, err = _run(capsys, "simulate", files / "plan.json", files / "square.csv", "--trials", "0")
    assert code == 2 and "must be at least 1" in err


def test_a_planar_hand_file_drives_the_fingers(files, capsys):
    traj = files / "t.csv"
    code, out, err = _run(capsys, "simulate", files / "hand_plan.json", files / "square.csv",
                          "--hand", files / "hand.json", "--no-disturb", "--trajectory", traj)
    assert code == 0, err
    assert out.startswith("held") and "planar hand" in out
    assert "q1_1" in traj.read_text().splitlines()[0]


def test_a_plan_the_hand_cannot_follow_exits_1(files, capsys):
    # finger 2 of the reference hand does not reach the left edge (arc length 3.5)
    code, out, _ = _run(capsys, "simulate", files / "plan.json", files / "square.csv",
                        "--hand", files / "hand.json", "--no-disturb")
    assert code == 1 and out.startswith("unreachable: the hand cannot follow the start grasp")
