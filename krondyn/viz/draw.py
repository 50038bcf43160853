r"""The chain drawn in 3D: link frames, joint axes, centres of mass, the tool frame.

:func:`robot_pose` computes what is drawn, as numbers, all in the base frame
(frame 0):

* the link frames :math:`T_{0,i}` (paper eq. 15), i = 1..n — from a compiled
  model's ``fk(q)`` when one is given, else from the core's numeric forward
  kinematics :func:`krondyn.chain.link_transforms`;
* the joint frames :math:`T_{0,i}\,P_i^{-1} = T_{0,i-1}\,O_i\,\mathrm{motion}_i(q_i)`
  (origin O, tip P, ``docs/conventions.md``): joint i turns about / slides
  along ``axis_i`` through this frame's origin (Pinocchio's ``oMi``);
* the joint axes :math:`R_{0,i}\,P_i^{-1} a_i` (unit vectors);
* the centres of mass :math:`p^0_{C_i} = T_{0,i}\,r_{C_i}` (eq. 17; drawn for links with mass);
* the tool frame :math:`T_{0,n}\,T_{n,\mathrm{tool}}` (the robot's ``tool``:
  a robot file's ``tool:`` key, a URDF's ``--tip`` link behind fixed joints;
  ``fk(q, link="tool")`` with a compiled model).

:func:`draw_robot` draws it with matplotlib: the links as segments through
the frame origins in chain order (base, joint 1, frame 1, joint 2, …, frame n,
tool), each link frame as a small triad (x red, y green, z blue), each joint
axis as a grey line through the joint (dashed for a prismatic joint), each
centre of mass as a dot, the tool frame as a larger triad. Every artist has a
``gid`` naming what it shows (``"links"``, ``"link frames"``, ``"joints"``,
``"joint axes"``, ``"centres of mass"``, ``"tool"``, ``"frame x"`` …), so that
what was drawn can be read back (``tests/test_viz.py`` compares it with
Pinocchio's forward kinematics).

>>> import numpy as np, krondyn
>>> from krondyn.viz import robot_pose
>>> pose = robot_pose(krondyn.load("planar2r"), [0.0, np.pi / 2])
>>> pose.T_0_i.shape, pose.joint_axes.shape
((2, 4, 4), (2, 3))
>>> np.round(pose.points, 6).tolist()[-1]     # the tip: (l1, l2, 0) with l1 = 1, l2 = 0.8
[1.0, 0.8, 0.0]
"""
from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..chain import ChainNumbers, chain_numbers, link_transforms
from ..errors import KrondynError, StateError, printable
from ..text import plot_text

__all__ = ["Pose", "robot_pose", "tool_transform", "draw_pose", "draw_robot", "figure_bytes", "save_figure_file", "FORMATS"]

#: file suffix → matplotlib format accepted by :func:`save_figure_file`
FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}

_INSTALL = "matplotlib is needed for the pictures; install with pip install 'krondyn[plot]'"


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Pose:
    """The chain at one q, in the base frame (read-only arrays).

    Attributes
    ----------
    q : (n,) the joint values
    T_0_i : (n, 4, 4) link frames i = 1..n (eq. 15)
    joint_frames : (n, 4, 4) joint frames T_0_i · tip_i⁻¹ (the joint moves about / along its axis there)
    joint_axes : (n, 3) unit joint axes
    p_C0_i : (n, 3) centres of mass
    tool : (4, 4) or None, the tool frame
    kinds : tuple of "revolute" | "prismatic"
    masses : (n,) the links' masses (a massless link's centre of mass is not drawn)
    source : str, where T_0_i came from ("compiled fk" or "krondyn.chain")
    parents : tuple, λ(i) per link (None: the base) of a kinematic tree; empty for a chain
    names : tuple of str, the links' names (a tree's frames are labelled with them)
    base : (4, 4) or None, the base frame in the world (a floating base's pose); None: the identity
    """
    q: np.ndarray
    T_0_i: np.ndarray
    joint_frames: np.ndarray
    joint_axes: np.ndarray
    p_C0_i: np.ndarray
    tool: np.ndarray | None
    kinds: tuple[str, ...]
    masses: np.ndarray
    source: str
    parents: tuple = ()
    names: tuple = ()
    base: np.ndarray | None = None

    @property
    def origin(self) -> np.ndarray:
        """The base frame's origin (the world's origin for a fixed base)."""
        return np.zeros(3) if self.base is None else self.base[:3, 3]

    @property
    def n(self) -> int:
        return len(self.kinds)

    @property
    def polyline(self) -> np.ndarray:
        """The links as drawn: :attr:`points` for a chain; for a tree one piece per link —
        the parent's frame (or the base), joint i, frame i — the pieces apart by a row of NaN
        (matplotlib breaks the line there), then frame n → tool."""
        if not self.parents:
            return self.points
        gap = np.full(3, np.nan)
        pts = []
        for i, (J, T) in enumerate(zip(self.joint_frames, self.T_0_i)):
            p = self.parents[i]
            pts += [self.origin if p is None else self.T_0_i[p][:3, 3], J[:3, 3], T[:3, 3], gap]
        if self.tool is not None:
            pts += [self.T_0_i[-1][:3, 3], self.tool[:3, 3]]
        return np.array(pts)

    @property
    def points(self) -> np.ndarray:
        """(2n + 1 [+ 1], 3): the links' polyline — base, joint 1, frame 1, …, frame n [, tool]."""
        pts = [self.origin]
        for J, T in zip(self.joint_frames, self.T_0_i):
            pts += [J[:3, 3], T[:3, 3]]
        if self.tool is not None:
            pts.append(self.tool[:3, 3])
        return np.array(pts)


def _chain(robot) -> ChainNumbers:
    return robot if isinstance(robot, ChainNumbers) else chain_numbers(robot, tree=True)


def tool_transform(robot) -> np.ndarray | None:
    """The robot's tool frame T_n_tool (a fixed transform from link frame n) as floats,
    or None if the description has none.

    Raises
    ------
    KrondynError
        If an entry has a parameter without a value.
    """
    tool = getattr(robot, "tool", None)
    if tool is None:
        return None
    if isinstance(tool, np.ndarray):
        return tool
    import symengine as se
    values = {se.Symbol(k): se.RealDouble(v) for k, v in getattr(robot, "parameters", ())}
    out = np.empty((4, 4))
    for r, row in enumerate(tool):
        for c, e in enumerate(row):
            e = e.subs(values) if e.free_symbols else e
            if e.free_symbols:
                names = ", ".join(sorted(str(x) for x in e.free_symbols))
                raise KrondynError(f"{getattr(robot, 'source', '<robot>')}: tool: no value for {names}")
            out[r, c] = float(e)
    return out


def robot_pose(robot, q, *, model=None, chain: ChainNumbers | None = None, tool=None) -> Pose:
    """The drawn quantities of *robot* at one joint state *q* (module docstring).

    Parameters
    ----------
    robot : Robot or ChainNumbers
        Every parameter must have a value.
    q : array_like, shape (n,)
        The coordinates; of a floating robot the configuration, shape (nq,) = (7 + n,): the
        base's position and unit quaternion (x, y, z, w) in the world, then the joints; the
        frames are then drawn in the world frame.
    model : NumericModel, optional, keyword-only
        A compiled model (``krondyn.compile``); its ``fk`` gives the link
        frames and the tool frame when it has one (of the joints only, on a floating base).
    chain : ChainNumbers, optional, keyword-only
        ``chain_numbers(robot)``, if already at hand (saves re-evaluating the
        description, e.g. for every frame of an animation).
    tool : (4, 4), optional, keyword-only
        T_n_tool, if already at hand (default: :func:`tool_transform` of
        *robot*); not used with a *model*, whose ``fk(q, link="tool")`` is.

    Returns
    -------
    Pose

    Raises
    ------
    StateError
        If q does not have shape (n,) or is not finite.
    """
    chain = _chain(robot) if chain is None else chain
    n = chain.n
    base = None
    if getattr(robot, "floating", False):     # q = [p_WB, quaternion (x, y, z, w), joints]
        from ..configuration import ConfigurationSpace
        from ..lie import quat_to_matrix
        q = ConfigurationSpace.of(robot).check(q)
        if q.ndim != 1:
            raise StateError(f"q: expected one configuration, shape ({robot.nq},), got {q.shape}")
        base = np.eye(4)
        base[:3, :3], base[:3, 3] = quat_to_matrix(q[3:7]), q[:3]
        q = q[7:]
    try:
        q = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise StateError("q: not an array of numbers") from None
    nq = chain.mimic[0].shape[1] if chain.mimic else n       # mimic joints: q holds the coordinates
    if q.shape != (nq,):
        raise StateError(f"q: expected shape ({nq},), got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise StateError("q: contains non-finite values")
    fk = getattr(model, "fk", None)
    if fk is not None:
        T = np.asarray(fk(q), dtype=float).reshape(n, 4, 4)
        source = "compiled fk"
        try:
            tool = np.asarray(fk(q, link="tool"), dtype=float).reshape(4, 4)
        except KrondynError:
            tool = None
    else:
        T = np.array(link_transforms(chain, q)).reshape(n, 4, 4)
        source = "krondyn.chain"
        if tool is None and not isinstance(robot, ChainNumbers):
            tool = tool_transform(robot)
        tool = None if tool is None else T[-1] @ np.asarray(tool, dtype=float).reshape(4, 4)
    if base is not None:                      # a floating base: every frame from the base's pose
        T = base @ T
        tool = None if tool is None else base @ tool
    joints = np.array([Ti @ np.linalg.inv(link.tip) for Ti, link in zip(T, chain.links)]).reshape(n, 4, 4)
    axes = np.array([J[:3, :3] @ link.axis for J, link in zip(joints, chain.links)]).reshape(n, 3)
    coms = np.array([Ti[:3, :3] @ link.com + Ti[:3, 3] for Ti, link in zip(T, chain.links)]).reshape(n, 3)
    return Pose(q=_frozen(chain.full_q(q)), T_0_i=_frozen(T), joint_frames=_frozen(joints), joint_axes=_frozen(axes),
                p_C0_i=_frozen(coms), tool=None if tool is None else _frozen(tool),
                kinds=tuple(link.kind for link in chain.links),
                masses=_frozen([link.mass for link in chain.links]), source=source,
                parents=tuple(chain.parents), names=tuple(link.name for link in chain.links),
                base=None if base is None else _frozen(base))


def agg_figure(figsize, *, install: str = _INSTALL):
    """A matplotlib Figure on an Agg canvas, outside pyplot (no global state: a Jupyter
    session's backend is left alone; ``fig.subplots`` makes the axes).

    Parameters
    ----------
    figsize : (float, float)
        Width and height in inches.
    install : str, optional
        The one-line message of the :class:`KrondynError` raised without matplotlib.
    """
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        import mpl_toolkits.mplot3d  # noqa: F401  (registers the 3d projection)
    except ImportError:
        raise KrondynError(install) from None
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def robot_png(robot) -> bytes | None:
    """The chain drawn at q = 0, as PNG, for Jupyter (``Robot._repr_png_``, set by
    :mod:`krondyn.viz` on import, which ``import krondyn`` does).

    None (Jupyter then shows the text repr) when a parameter has no value
    or matplotlib is not installed.
    """
    if robot.free_symbols:
        return None
    try:
        return figure_bytes(draw_robot(robot), "png", dpi=80)
    except KrondynError:
        return None


def _scale(chain: ChainNumbers) -> float:
    """A length for the triads: a tenth of the chain's reach (the sum of its fixed offsets)."""
    reach = sum(float(np.linalg.norm(l.origin[:3, 3]) + np.linalg.norm(l.tip[:3, 3])) for l in chain.links)
    return 0.1 * reach if reach > 0 else 0.1


class _Artists:
    """The artists of one drawing, updated in place by :meth:`update` (for animations)."""

    COLORS = ("tab:red", "tab:green", "tab:blue")

    def __init__(self, ax, pose: Pose, length: float):
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        self.ax, self.length = ax, length
        empty = np.zeros((0, 2, 3))
        self.links, = ax.plot([], [], [], color="0.25", lw=2.5, solid_capstyle="round", gid="links", label="links")
        self.frames, = ax.plot([], [], [], ls="none", marker="o", ms=3.5, color="k", gid="link frames",
                               label="link frames")
        self.joints, = ax.plot([], [], [], ls="none", marker="s", ms=5, mfc="white", mec="0.2",
                               gid="joints", label="joints")
        self.coms, = ax.plot([], [], [], ls="none", marker="o", ms=6, color="tab:orange", alpha=0.85,
                             gid="centres of mass", label="centres of mass")
        self.triads = []
        for k, (letter, color) in enumerate(zip("xyz", self.COLORS)):
            c = Line3DCollection(empty, colors=color, linewidths=1.2, gid=f"frame {letter}")
            ax.add_collection3d(c, autolim=False)
            self.triads.append(c)
        self.axes_rev = Line3DCollection(empty, colors="0.55", linewidths=1.0, gid="joint axes")
        self.axes_pri = Line3DCollection(empty, colors="0.55", linewidths=1.0, linestyles="dashed",
                                         gid="joint axes (prismatic)")
        ax.add_collection3d(self.axes_rev, autolim=False)
        ax.add_collection3d(self.axes_pri, autolim=False)
        self.tool = []
        if pose.tool is not None:
            for letter, color in zip("xyz", self.COLORS):
                c = Line3DCollection(empty, colors=color, linewidths=2.6, gid=f"tool {letter}",
                                     label="tool frame" if letter == "x" else None)
                ax.add_collection3d(c, autolim=False)
                self.tool.append(c)
        # a tree's link frames are labelled (number and link name): which branch is which
        self.labels = [ax.text(*T[:3, 3], f" {i + 1} {plot_text(name)}", fontsize=6, color="0.2",
                               gid=f"label {i + 1}") for i, (T, name) in enumerate(zip(pose.T_0_i, pose.names))] \
            if pose.parents else []
        self.update(pose)

    def update(self, pose: Pose):
        L = self.length
        pts = pose.polyline
        self.links.set_data_3d(pts[:, 0], pts[:, 1], pts[:, 2])
        for label, T in zip(self.labels, pose.T_0_i):
            label.set_position_3d(T[:3, 3])
        o = pose.T_0_i[:, :3, 3]
        self.frames.set_data_3d(o[:, 0], o[:, 1], o[:, 2])
        j = pose.joint_frames[:, :3, 3]
        self.joints.set_data_3d(j[:, 0], j[:, 1], j[:, 2])
        c = pose.p_C0_i[pose.masses > 0]
        self.coms.set_data_3d(c[:, 0], c[:, 1], c[:, 2])
        frames = np.concatenate([(np.eye(4) if pose.base is None else pose.base)[None], pose.T_0_i])  # the base frame too
        for k, coll in enumerate(self.triads):
            coll.set_segments([[T[:3, 3], T[:3, 3] + L * T[:3, k]] for T in frames])
        rev = [[p - 0.8 * L * a, p + 0.8 * L * a] for p, a, kind in zip(j, pose.joint_axes, pose.kinds)
               if kind == "revolute"]
        pri = [[p - 0.8 * L * a, p + 0.8 * L * a] for p, a, kind in zip(j, pose.joint_axes, pose.kinds)
               if kind != "revolute"]
        self.axes_rev.set_segments(rev)
        self.axes_pri.set_segments(pri)
        if pose.tool is not None:
            T = pose.tool
            for k, coll in enumerate(self.tool):
                coll.set_segments([[T[:3, 3], T[:3, 3] + 1.6 * L * T[:3, k]]])
        return [self.links, self.frames, self.joints, self.coms, *self.triads, self.axes_rev, self.axes_pri,
                *self.tool, *self.labels]


def _limits(ax, points: np.ndarray, margin: float):
    """Equal-scale axes around *points* (m, 3)."""
    if points.size and not (np.all(np.isfinite(points)) and np.max(np.abs(points)) <= MAX_DRAWN_DISTANCE):
        far = float(np.max(np.abs(np.nan_to_num(points, nan=np.inf))))
        raise KrondynError(f"a drawn point is at {far:.3g} m from the base; krondyn draws chains within "
                           f"{MAX_DRAWN_DISTANCE:g} m")
    lo, hi = points.min(axis=0) - margin, points.max(axis=0) + margin
    centre, half = (lo + hi) / 2, float(max((hi - lo).max() / 2, margin))
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.tick_params(labelsize=7)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")


#: the farthest point (m from the base) a drawing may contain: beyond it matplotlib's tick
#: computation overflows (a tool frame at 1e308 m ended in a ValueError traceback)
MAX_DRAWN_DISTANCE = 1e12


def _check_extent(pose: Pose, source: str | None = None) -> None:
    """A one-line :class:`KrondynError` if a frame or centre of mass of *pose* is not finite
    or farther than :data:`MAX_DRAWN_DISTANCE` from the base (*source*: the robot's file,
    for the message)."""
    where = f"{printable(source)}: " if source else ""
    named = [(f"link frame {i + 1}", T[:3, 3]) for i, T in enumerate(pose.T_0_i)]
    named += [(f"centre of mass {i + 1}", p) for i, p in enumerate(pose.p_C0_i)]
    if pose.tool is not None:
        named.append(("the tool frame", pose.tool[:3, 3]))
    for what, p in named:
        p = np.asarray(p, dtype=float)
        if not np.all(np.isfinite(p)):
            raise KrondynError(f"{where}{what} is not finite at this q ({p.tolist()}): nothing to draw")
        far = float(np.max(np.abs(p)))
        if far > MAX_DRAWN_DISTANCE:
            raise KrondynError(f"{where}{what} is at {far:.3g} m from the base; krondyn draws chains within "
                               f"{MAX_DRAWN_DISTANCE:g} m")


def _extent_points(pose: Pose, length: float) -> np.ndarray:
    extra = [pose.p_C0_i, pose.T_0_i[:, :3, 3]]
    if pose.tool is not None:
        extra.append(pose.tool[None, :3, 3])
    return np.concatenate([pose.points, *extra])


def draw_pose(pose: Pose, *, ax=None, length: float = 0.1, title: str | None = None, limits=None,
              elev: float = 25.0, azim: float = -60.0, legend: bool = True):
    """Draw *pose* into a 3D matplotlib axes (a new figure if *ax* is None).

    Parameters
    ----------
    pose : Pose
    ax : mpl_toolkits.mplot3d.Axes3D, optional, keyword-only
    length : float, keyword-only
        Length of the link frames' triads (m); the tool triad is 1.6 × longer.
    title : str, optional, keyword-only
    limits : array_like (m, 3), optional, keyword-only
        Points the axes must contain (default: the pose's own).
    elev, azim : float, keyword-only
        The view, in degrees (matplotlib's ``view_init``).
    legend : bool, keyword-only

    Returns
    -------
    (Figure, _Artists)
        The figure and the drawn artists (``.update(pose)`` redraws in place).
    """
    _check_extent(pose)
    if ax is None:
        fig = agg_figure((5.5, 5.5))
        ax = fig.add_subplot(projection="3d")
    else:
        fig = ax.figure
    artists = _Artists(ax, pose, length)
    pts = _extent_points(pose, length) if limits is None else np.asarray(limits, dtype=float).reshape(-1, 3)
    _limits(ax, pts, 1.8 * length)
    ax.view_init(elev=elev, azim=azim)
    if title:
        ax.set_title(plot_text(title), fontsize=10)          # literal text: no mathtext
    if legend:
        ax.legend(loc="upper left", fontsize=7, framealpha=0.6)
    return fig, artists


def draw_robot(robot, q=None, *, model=None, ax=None, title: str | None = None, elev: float = 25.0,
               azim: float = -60.0):
    """A 3D drawing of *robot* at *q*: link frames, joint axes, centres of mass, the tool frame.

    Parameters
    ----------
    robot : Robot
        Every parameter must have a value.
    q : array_like, shape (n,), optional
        Default zeros.
    model : NumericModel, optional, keyword-only
        Use its compiled ``fk`` for the link frames (and its tool frame).
    ax : Axes3D, optional, keyword-only
        Draw into it (e.g. a subplot of a pyplot figure in a notebook).
    title : str, optional, keyword-only
        Default: the robot's name and q.
    elev, azim : float, keyword-only
        The view, in degrees.

    Returns
    -------
    matplotlib.figure.Figure
        On an Agg canvas; write it with :func:`save_figure_file`.

    Examples
    --------
    >>> import krondyn
    >>> from krondyn.viz import draw_robot, figure_bytes
    >>> fig = draw_robot(krondyn.load("paper-3link"), [0.3, -0.5, 0.8])
    >>> figure_bytes(fig, "png")[:4]
    b'\\x89PNG'
    """
    chain = _chain(robot)
    floating = getattr(robot, "floating", False)
    if q is None:
        q = np.concatenate([[0.0] * 6 + [1.0], np.zeros(robot.n)]) if floating else np.zeros(chain.n)
    tool = None if isinstance(robot, ChainNumbers) else tool_transform(robot)
    pose = robot_pose(robot if floating else chain, q, model=model, chain=chain, tool=tool)
    if title is None:
        title = f"{chain.name}: q = [" + ", ".join(f"{x:.3g}" for x in pose.q) + "]"
    _check_extent(pose, None if isinstance(robot, ChainNumbers) else getattr(robot, "source", None))
    fig, _ = draw_pose(pose, ax=ax, length=_scale(chain), title=title, elev=elev, azim=azim)
    return fig


def figure_bytes(fig, fmt: str = "png", *, dpi: int = 110) -> bytes:
    """The figure rendered as *fmt* ("png", "svg" or "pdf") bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi)
    return buf.getvalue()


def save_figure_file(fig, path, *, option: str = "path", dpi: int = 110) -> Path:
    """Write *fig* to *path* atomically; the format is the suffix (.png, .svg or .pdf).

    Raises
    ------
    KrondynError
        Naming *option* if the suffix is none of those.
    """
    from ..io.files import write_atomic
    path = Path(path)
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise KrondynError(f"{option}: {path.name}: unknown picture format {path.suffix or '(none)'!r} "
                           f"(expected {', '.join(FORMATS)})")
    write_atomic(path, figure_bytes(fig, fmt, dpi=dpi))
    return path
