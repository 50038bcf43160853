"""An animation of a simulated run: the chain drawn at sampled states.

:func:`animate_result` picks at most *max_frames* samples of a
:class:`~krondyn.sim.integrate.SimulationResult`, evenly spaced in time,
draws the chain at each (:mod:`krondyn.viz.draw`, the same artists updated in
place) and writes

* ``.gif``: matplotlib's ``PillowWriter`` (Pillow ships with matplotlib);
* ``.html``: one self-contained page (``FuncAnimation.to_jshtml``, the
  frames embedded as PNG, with play / step controls).

The frame rate plays the run in real time when that needs at most ``fps``
frames per second, and slower otherwise; the axes are fixed to contain every
drawn frame. The tool's path so far is drawn as a thin line.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from ..chain import chain_numbers
from ..errors import KrondynError, OptionError
from ..text import plot_text

__all__ = ["animate_result", "ANIMATION_FORMATS", "frame_indices"]

#: file suffix → what is written
ANIMATION_FORMATS = {".gif": "gif", ".html": "html"}


def frame_indices(t, max_frames: int) -> np.ndarray:
    """Indices of at most *max_frames* samples of the times *t*, evenly spaced in time,
    always including the first and the last.

    >>> frame_indices([0.0, 0.1, 0.2, 0.3, 0.4], 3).tolist()
    [0, 2, 4]
    """
    t = np.asarray(t, dtype=float)
    if len(t) == 0:
        return np.zeros(0, dtype=int)
    if len(t) <= max_frames:
        return np.arange(len(t))
    targets = np.linspace(t[0], t[-1], max_frames)
    idx = np.searchsorted(t, targets).clip(0, len(t) - 1)
    return np.unique(idx)


def animate_result(robot, result, path, *, model=None, max_frames: int = 120, fps: float = 25.0,
                   dpi: int = 80, title: str | None = None, option: str = "path") -> dict:
    """Write an animation of *result* (a SimulationResult of *robot*) to *path*.

    Parameters
    ----------
    robot : Robot
    result : SimulationResult
        Its ``t`` and ``q`` are used.
    path : str or Path
        ``*.gif`` or ``*.html``.
    model : NumericModel, optional, keyword-only
        Use its compiled ``fk`` for the link frames (and its tool frame).
    max_frames : int, keyword-only
        At most this many frames (default 120; the file's size is bounded by it).
    fps : float, keyword-only
        At most this many frames per second of the animation.
    dpi : int, keyword-only
        Resolution (the figure is 5 × 5 in).
    option : str, keyword-only
        The name of *path* in error messages (e.g. ``--animate``).

    Returns
    -------
    dict
        ``{"path", "frames", "indices", "fps", "figure"}``: what was written, the
        number of frames, the sample indices drawn (ndarray), the frame rate, and
        the figure (showing the last frame).

    Raises
    ------
    KrondynError
        If the suffix is neither .gif nor .html, or the result has no samples.
    """
    from .draw import _extent_points, agg_figure, _scale, draw_pose, robot_pose, tool_transform

    path = Path(path)
    kind = ANIMATION_FORMATS.get(path.suffix.lower())
    if kind is None:
        raise KrondynError(f"{option}: {path.name}: unknown animation format {path.suffix or '(none)'!r} "
                           f"(expected {', '.join(ANIMATION_FORMATS)})")
    if not (isinstance(max_frames, int) and max_frames >= 2):
        raise OptionError(f"max_frames: must be an integer ≥ 2, got {max_frames!r}")
    if not (np.isfinite(fps) and fps > 0):
        raise OptionError(f"fps: must be positive, got {fps!r}")
    t, q = np.asarray(result.t, dtype=float), np.asarray(result.q, dtype=float)
    if len(t) == 0:
        raise KrondynError(f"{option}: the run has no samples to animate")
    chain = chain_numbers(robot, tree=True)
    idx = frame_indices(t, max_frames)
    tool = tool_transform(robot)
    poses = [robot_pose(chain, q[k], model=model, chain=chain, tool=tool) for k in idx]
    duration = float(t[idx[-1]] - t[idx[0]])
    rate = float(min(fps, (len(idx) - 1) / duration)) if duration > 0 and len(idx) > 1 else float(fps)
    length = _scale(chain)
    everything = np.concatenate([_extent_points(p, length) for p in poses])

    from matplotlib import animation

    fig = agg_figure((5.0, 5.0))
    ax = fig.add_subplot(projection="3d")
    name = title or chain.name
    _, artists = draw_pose(poses[0], ax=ax, length=length, limits=everything, title=f"{name}: t = {t[idx[0]]:.3f} s")
    tips = np.array([p.points[-1] for p in poses])
    trace, = ax.plot([], [], [], color="tab:purple", lw=0.8, alpha=0.7, gid="tool path")

    def frame(k):
        drawn = artists.update(poses[k])
        trace.set_data_3d(tips[: k + 1, 0], tips[: k + 1, 1], tips[: k + 1, 2])
        ax.set_title(plot_text(f"{name}: t = {t[idx[k]]:.3f} s"), fontsize=10)
        return [*drawn, trace]

    anim = animation.FuncAnimation(fig, frame, frames=len(poses), interval=1000.0 / rate, blit=False)
    from ..io.files import write_atomic
    if kind == "gif":
        fd, tmp = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".", prefix=f".{path.name}.",
                                   suffix=".gif")
        os.close(fd)
        try:
            anim.save(tmp, writer=animation.PillowWriter(fps=rate), dpi=dpi)
            data = Path(tmp).read_bytes()
        finally:
            Path(tmp).unlink(missing_ok=True)
        write_atomic(path, data)
    else:
        import matplotlib
        fig.set_dpi(dpi)
        # JPEG frames: about a fifth of PNG's size for these drawings
        with matplotlib.rc_context({"animation.frame_format": "jpeg", "animation.embed_limit": 64.0}):
            html = anim.to_jshtml(fps=rate, embed_frames=True, default_mode="loop")
        page = ("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>krondyn animation</title></head>"
                f"<body>\n{html}\n</body></html>\n")
        write_atomic(path, page)
    return {"path": path, "frames": len(poses), "indices": idx, "fps": rate, "figure": fig}
