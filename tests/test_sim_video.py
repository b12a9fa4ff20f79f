"""Videos of a run: MuJoCo's renderer (icr_regrasp.sim.video) or frames drawn from the states
(icr_regrasp.viz.sim)."""

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.sim import SimConfig, simulate_plan
from icr_regrasp.sim.scene import build_scene
from icr_regrasp.sim.video import RenderUnavailable, frame_indices, render_frames
from icr_regrasp.viz.sim import check_video_path, draw_frames, plot_run, write_frames

SQUARE = ir.Polygon([[0, 0], [1, 0], [1, 1], [0, 1]])
PLAN = ir.Plan(4.0, 20.0, "fewest", {"1": 1.5, "2": 3.5}, {"u": 1.5, "w": 3.5}, None, [])


@pytest.fixture(scope="module")
def run():
    return simulate_plan(SQUARE, PLAN, support="palm", squeeze=0.5, config=SimConfig(disturb=False))


def test_frames_from_states_show_the_object(run, tmp_path):
    sc = build_scene(SQUARE, mu=run.options["mu"])
    idx = frame_indices(run, fps=10)
    frames = draw_frames(SQUARE, run.states, sc.scale, sc.centroid, sc.radius, idx[:3])
    assert len(frames) == 3 and frames[0].dtype == np.uint8 and frames[0].shape[2] == 3
    assert (frames[0] < 250).any()                        # something is drawn
    write_frames(frames, tmp_path / "a.gif", fps=10)
    assert (tmp_path / "a.gif").stat().st_size > 0


def test_mujoco_renders_or_says_why(run):
    sc = build_scene(SQUARE, mu=run.options["mu"])
    try:
        frames = render_frames(sc, run, fps=5, width=64, height=48)
    except RenderUnavailable:
        pytest.skip("no OpenGL back-end here")
    assert frames and frames[0].shape == (48, 64, 3) and frames[0].std() > 0


def test_run_plot_and_video_path_checks(run):
    fig = plot_run([run], ["square"])
    assert len(fig.axes) == 2
    with pytest.raises(ir.InvalidInputError, match="needs a .gif or .mp4"):
        check_video_path("x.avi")
