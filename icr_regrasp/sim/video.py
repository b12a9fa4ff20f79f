"""Frames of a simulated run rendered by MuJoCo's off-screen renderer.

:func:`render_frames` replays the recorded states of a
:class:`~icr_regrasp.sim.metrics.SimResult` in the scene and renders them from
above.  It needs an OpenGL back-end (``MUJOCO_GL=egl`` works headless; it is
set when nothing else is); where none works it raises
:class:`RenderUnavailable` and the caller draws the frames from the recorded
states instead (:func:`icr_regrasp.viz.sim.draw_frames`).
"""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import IcrRegraspError
from .scene import FINGERS, import_mujoco

__all__ = ["RenderUnavailable", "render_frames", "frame_indices"]


class RenderUnavailable(IcrRegraspError):
    """No OpenGL back-end could render (the frames are drawn from the states instead)."""


def frame_indices(result, fps=25, *, max_frames=400):
    """Indices of the recorded states shown at ``fps`` frames per simulated second.

    Examples
    --------
    >>> class R: states = {"time": np.arange(0, 2, 0.005)}
    >>> len(frame_indices(R(), fps=10))
    20
    """
    t = np.asarray(result.states["time"], float)
    if len(t) == 0:
        return np.zeros(0, int)
    want = np.arange(t[0], t[-1] + 1e-12, 1.0 / fps)
    idx = np.unique(np.minimum(np.searchsorted(t, want), len(t) - 1))
    if len(idx) > max_frames:
        idx = idx[np.linspace(0, len(idx) - 1, max_frames).astype(int)]
    return idx


def render_frames(scene, result, *, fps=25, width=480, height=360):
    """RGB frames (``uint8``, ``(height, width, 3)`` each) of a run, seen from above.

    Raises
    ------
    RenderUnavailable
        If MuJoCo cannot create an off-screen OpenGL context.
    """
    mujoco = import_mujoco()
    m = scene.model()
    d = mujoco.MjData(m)
    try:
        renderer = mujoco.Renderer(m, height, width)
    except Exception as err:  # no GL back-end: the message differs between platforms
        raise RenderUnavailable(f"MuJoCo cannot render off-screen here: {err}") from err
    cam = mujoco.MjvCamera()
    cam.lookat[:] = (0.0, 0.0, scene.z_mid)
    cam.distance = 2.2 * scene.size
    cam.elevation = -90.0 if scene.support == "palm" else -89.9
    cam.azimuth = 90.0
    q_obj, q_f = _addresses(m, scene)
    st = result.states
    frames = []
    try:
        for j in frame_indices(result, fps):
            x, y, th = st["pose"][j]
            if scene.support == "palm":
                d.qpos[q_obj:q_obj + 7] = (x, y, scene.z_mid, math.cos(th / 2), 0.0, 0.0,
                                           math.sin(th / 2))
            else:
                d.qpos[q_obj:q_obj + 3] = (x, y, th)
            d.qpos[q_f] = st["finger_qpos"][j]
            mujoco.mj_forward(m, d)
            renderer.update_scene(d, camera=cam)
            frames.append(renderer.render().copy())
    finally:
        renderer.close()
    return frames


def _addresses(m, scene):
    mujoco = import_mujoco()
    if scene.support == "palm":
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "object")
    else:
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "ox")
    fq = np.array([[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"f{f}{a}")]
                    for a in ("xyz" if scene.hand is None else "zab")] for f in FINGERS])
    return int(m.jnt_qposadr[j]), fq
