"""Pictures of a robot: the chain drawn in 3D, and animations of simulated runs.

* :func:`~krondyn.viz.draw.robot_pose` — the chain at one q as numbers: link
  frames T_0_i (paper eq. 15), joint frames and axes, centres of mass p_C0_i,
  the tool frame (from a compiled model's ``fk`` when given, else from
  :func:`krondyn.chain.link_transforms`).
* :func:`~krondyn.viz.draw.draw_robot` — a matplotlib figure of that pose;
  :func:`~krondyn.viz.draw.save_figure_file` writes it (PNG, SVG or PDF).
* :func:`~krondyn.viz.animate.animate_result` — an animation of a
  :class:`~krondyn.sim.integrate.SimulationResult` (GIF or a self-contained
  HTML page), with a bounded number of frames.

* :func:`~krondyn.viz.view.view` (``krondyn.view``, ``krondyn view``) — an interactive 3-D
  view in the browser (viser, ``pip install 'krondyn[view]'``): a URDF's visual meshes or link
  geometry (:mod:`krondyn.viz.scene`), frames, centres of mass, playback of a run. Imported
  with ``krondyn.viz.view``; viser only when a view is opened.

matplotlib is optional (``pip install 'krondyn[plot]'``) and imported only
inside these functions. They never touch pyplot's global state: figures are
``matplotlib.figure.Figure`` objects on an Agg canvas, so a Jupyter session's
own backend is left alone.
"""
from __future__ import annotations

from ..robot import Robot
from .animate import animate_result
from .draw import Pose, agg_figure, draw_pose, draw_robot, figure_bytes, robot_pose, robot_png, save_figure_file

__all__ = ["Pose", "robot_pose", "draw_pose", "draw_robot", "figure_bytes", "save_figure_file", "animate_result",
           "agg_figure", "robot_png"]

# Jupyter shows a Robot as its picture at q = 0. The hook is set here, on krondyn's own class,
# so that the description (robot.py) never imports the drawing code.
Robot._repr_png_ = robot_png
