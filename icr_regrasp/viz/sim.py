"""Pictures of a simulated run, drawn from its recorded states (no MuJoCo objects).

:func:`draw_frames` draws the object and the fingertips at recorded states (the
fallback when no OpenGL back-end can render), :func:`plot_run` draws a run's
object drift and contact forces over time, and :func:`write_frames` writes RGB
frames as a GIF (Pillow) or an MP4 (ffmpeg).
"""

from __future__ import annotations

import shutil
import subprocess

import numpy as np

from ..core.errors import InvalidInputError
from ._base import FINGER_COLORS

__all__ = ["draw_frames", "plot_run", "write_frames", "check_video_path"]


def check_video_path(path) -> str:
    """The video kind of ``path`` (``"gif"`` or ``"mp4"``), checked before any work.

    Examples
    --------
    >>> check_video_path("run.gif")
    'gif'
    >>> check_video_path("run.avi")
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: --video needs a .gif or .mp4 file name, got 'run.avi'
    """
    p = str(path).lower()
    if p.endswith(".gif"):
        return "gif"
    if p.endswith(".mp4"):
        if shutil.which("ffmpeg") is None:
            raise InvalidInputError("an .mp4 video needs ffmpeg on the PATH; write a .gif instead")
        return "mp4"
    raise InvalidInputError(f"--video needs a .gif or .mp4 file name, got {str(path)!r}")


def draw_frames(polygon, states, scale, centroid, radius, indices, *, size_px=(480, 360), dpi=80):
    """RGB frames of the object (outline at its recorded pose) and the fingertips, from above.

    Parameters
    ----------
    polygon : Polygon
    states : dict
        ``pose`` (K, 3), ``fingers`` (K, 3, 3), ``force`` (K, 3), ``time`` (K,).
    scale, centroid : float, array_like
        The object frame (metres per shape unit, centroid in shape units).
    radius : float
        Fingertip radius (m).
    indices : array_like of int
        The states to draw.

    Returns
    -------
    list of ndarray
        ``uint8`` RGB images.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle
    from matplotlib.patches import Polygon as MplPolygon

    local = (np.asarray(polygon.vertices, float) - np.asarray(centroid, float)) * scale * 1e3
    reach = 1.6 * float(np.abs(local).max())
    w, h = size_px
    frames = []
    for j in indices:
        fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_axes([0, 0, 1, 1])
        x, y, th = states["pose"][j]
        c, s = np.cos(th), np.sin(th)
        world = local @ np.array([[c, s], [-s, c]]) + np.array([x, y]) * 1e3
        ax.add_patch(MplPolygon(world, closed=True, facecolor="0.8", edgecolor="0.3", gid="object"))
        for i, f in enumerate((1, 2, 3)):
            fx, fy, _ = np.asarray(states["fingers"][j][i]) * 1e3
            on = states["force"][j][i] > 0
            ax.add_patch(Circle((fx, fy), radius * 1e3, facecolor=FINGER_COLORS.get(f, "k"),
                                alpha=1.0 if on else 0.35, gid=f"finger {f}"))
        ax.text(0.02, 0.96, f"t = {states['time'][j]:.2f} s", transform=ax.transAxes, va="top",
                fontsize=9)
        ax.set_xlim(-reach * w / h, reach * w / h)
        ax.set_ylim(-reach, reach)
        ax.set_aspect("equal")
        ax.axis("off")
        canvas.draw()
        frames.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    return frames


def plot_run(results, labels, *, title=None):
    """Object drift (mm) and the smallest fingertip force over time for a few runs.

    Parameters
    ----------
    results : list of SimResult
    labels : list of str

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.2), dpi=100)
    a1, a2 = fig.subplots(2, 1, sharex=True)
    for r, lab in zip(results, labels):
        st = r.states
        p = np.asarray(st["pose"])
        drift = np.hypot(p[:, 0] - p[0, 0], p[:, 1] - p[0, 1]) * 1e3
        a1.plot(st["time"], drift, label=f"{lab} ({r.verdict})", lw=1.2)
        f = np.sort(np.asarray(st["force"]), axis=1)[:, -2]      # the second-largest: a 2-finger hold
        a2.plot(st["time"], f, lw=1.0)
    a1.set_ylabel("object moved (mm)")
    a1.set_yscale("symlog", linthresh=0.1)
    a1.legend(fontsize=7, loc="upper left")
    a2.set_ylabel("2nd-largest\nfinger force (N)")
    a2.set_xlabel("simulated time (s)")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def write_frames(frames, path, *, fps=25):
    """Write RGB frames as a GIF (Pillow) or an MP4 (ffmpeg), chosen by the suffix."""
    kind = check_video_path(path)
    if not frames:
        raise InvalidInputError("no frames to write")
    if kind == "gif":
        from PIL import Image

        imgs = [Image.fromarray(f) for f in frames]
        imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=int(1000 / fps), loop=0)
        return
    h, w = frames[0].shape[:2]
    cmd = [shutil.which("ffmpeg"), "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
           "-s", f"{w}x{h}", "-r", str(fps), "-i", "-", "-pix_fmt", "yuv420p", "-vf",
           "pad=ceil(iw/2)*2:ceil(ih/2)*2", str(path)]
    subprocess.run(cmd, input=b"".join(np.ascontiguousarray(f).tobytes() for f in frames), check=True)
