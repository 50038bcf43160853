r"""An interactive 3-D view of a robot in the browser (``krondyn view``, :func:`view`).

The scene (:mod:`krondyn.viz.scene`: a URDF's visual meshes, or link geometry) is served by
`viser <https://viser.studio>`_ (``pip install 'krondyn[view]'``, imported only here, when a
view is opened). The scene tree has one node per body — ``/robot/body0`` the base, ``/robot/body<i>``
link frame i — whose pose is :math:`T_{0,i}(q)` (paper eq. 15, :func:`krondyn.chain.link_transforms`);
the shapes, link-frame triads (``frames=True``), the tool frame and the centres of mass
(``com=True``, :math:`r_{C_i}` in link frame i, eq. 17) are fixed children of those nodes, so
moving the robot sends n poses. The controls panel holds a slider per joint, or, with a run
(:mod:`krondyn.io.runs`), a time slider with play / pause and the playback speed; q between samples
is interpolated linearly.

>>> import krondyn
>>> v = krondyn.view("planar2r", port=0, quiet=True)      # doctest: +SKIP
>>> v.url                                                  # doctest: +SKIP
'http://127.0.0.1:43127'
>>> v.set_q([0.3, -0.6]); v.close()                        # doctest: +SKIP
"""
from __future__ import annotations

import contextlib
import html
import io
import math
import os
import threading
import time
from pathlib import Path

import numpy as np

from ..errors import KrondynError, OptionError, printable

__all__ = ["Viewer", "view", "home_pose"]

_INSTALL = "viser is needed for the 3-D view; install with pip install 'krondyn[view]'"
_FRAME_SECONDS = 1 / 30
_COM_RGB = (200, 30, 160)
#: the camera's vertical field of view (degrees)
FOV_DEGREES = 50.0
#: the largest |q| shown (rad or m; as the references of krondyn.sim.control)
MAX_Q = 1e6
#: the fastest playback speed (times real time)
MAX_SPEED = 100.0


def _import_viser():
    try:
        import viser
        import viser.transforms  # noqa: F401
    except ImportError:
        raise KrondynError(_INSTALL) from None
    return viser


def home_pose(robot) -> np.ndarray:
    """The pose shown when none is given: the middle of each joint's position limits, 0 where
    a joint has none (a URDF's ``<limit>``, a robot file's ``limits``)."""
    q = np.zeros(robot.n)
    for i, limits in enumerate(_limits_of(robot)):
        if limits is not None:
            q[i] = (limits[0] + limits[1]) / 2
    return q


def _wxyz(R) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = 2 * math.sqrt(1 + tr)
        q = [s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2 * math.sqrt(1 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [(R[2, 1] - R[1, 2]) / s, s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif R[1, 1] > R[2, 2]:
        s = 2 * math.sqrt(1 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2 * math.sqrt(1 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4]
    q = np.array(q)
    return q / np.linalg.norm(q)


def _rgb(rgba) -> tuple[int, int, int]:
    return tuple(int(round(255 * min(max(c, 0.0), 1.0))) for c in rgba[:3])


def initial_camera(scene, q) -> dict:
    """Where the page's camera starts: looking at the middle of the shapes' frames and the base
    at *q*, from the front right and above, far enough to see them all.

    Returns ``{"position": (3,), "look_at": (3,), "up": (3,), "fov": vertical field of view in rad}``,
    in the base frame.
    """
    pts = np.vstack([[T[:3, 3] for T in scene.shape_transforms(q)], np.zeros((1, 3))])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 2 * scene.length)
    return {"position": centre + radius * np.array([1.9, -1.9, 1.1]), "look_at": centre,
            "up": np.array([0.0, 0.0, 1.0]), "fov": math.radians(FOV_DEGREES)}


def check_address(host, port, *, prefix: str = "") -> tuple[str, int]:
    """*host* (a name or address, no spaces) and *port* (0 … 65535; 0: any free port), checked
    (messages name ``{prefix}host`` and ``{prefix}port``)."""
    if not isinstance(host, str) or not host or len(host) > 255 or any(c.isspace() or not c.isprintable() for c in host):
        raise OptionError(f"{prefix}host: expected a host name or address, got {printable(repr(host), limit=80)}")
    if isinstance(port, bool) or not isinstance(port, (int, np.integer)) or not 0 <= int(port) <= 65535:
        raise OptionError(f"{prefix}port: expected an integer from 0 to 65535, got {printable(repr(port), limit=80)}")
    return host, int(port)


def check_bindable(host: str, *, prefix: str = "") -> None:
    """Raise :class:`OptionError` unless this machine can serve on *host* (tried on a free port):
    a name that does not resolve or an address of another machine (the server would otherwise
    retry port after port)."""
    import socket
    try:
        infos = socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except (socket.gaierror, UnicodeError) as exc:
        raise OptionError(f"{prefix}host: cannot resolve {printable(host, limit=80)} ({exc})") from None
    error = None
    for family, kind, proto, _, address in infos:
        try:
            with socket.socket(family, kind, proto) as probe:
                probe.bind(address)
            return
        except OSError as exc:
            error = exc
    raise OptionError(f"{prefix}host: cannot serve on {printable(host, limit=80)} "
                      f"({error.strerror if error is not None and error.strerror else error})")


class Viewer:
    """A running 3-D view: the server's :attr:`url`, the robot's pose, the playback.

    Made by :func:`view`; close it with :meth:`close` (or use it as a context manager).
    In Jupyter it displays as an IFrame of the page (:meth:`_repr_html_`).

    Attributes
    ----------
    url : str
        ``http://HOST:PORT`` of the page (the port actually bound).
    port : int
        The port bound.
    scene : Scene
        What is drawn (:func:`krondyn.viz.scene.build_scene`).
    run : Run or None
        The run played back.
    camera : dict
        Where the page's camera starts (:func:`initial_camera`).
    markers : dict
        The markers drawn on request: ``"frames"``, ``"tool"``, ``"com"`` → list of (body, viser handle).
    """

    def __init__(self, server, scene, run, q0, *, frames: bool, com: bool, host: str, limits=()):
        self._server = server
        self._limits = list(limits)
        self.scene = scene
        self.run = run
        self._lock = threading.RLock()
        self._closed = threading.Event()
        self._playing = False
        self._speed = 1.0
        self._q = np.array(q0, dtype=float)
        self._time = float(run.t[0]) if run is not None else None
        port = server.get_port()
        shown = "127.0.0.1" if host in ("0.0.0.0", "") else ("[::1]" if host == "::" else host)
        if ":" in shown and not shown.startswith("["):
            shown = f"[{shown}]"
        self.url = f"http://{shown}:{port}"
        self.port = port
        self._build(frames=frames, com=com)
        self._thread = None
        if run is not None:
            self._thread = threading.Thread(target=self._playback, name="krondyn-view-playback", daemon=True)
            self._thread.start()

    # -- the scene ------------------------------------------------------------
    def _build(self, *, frames: bool, com: bool) -> None:
        s = self._server.scene
        scene = self.scene
        L = scene.length
        s.world_axes.visible = False
        s.add_grid("/grid", width=12 * L, height=12 * L, cell_size=L, section_size=5 * L,
                   plane="xy", position=(0.0, 0.0, 0.0))
        self._bodies = []
        for b in range(scene.n + 1):
            self._bodies.append(s.add_frame(f"/robot/body{b}", show_axes=False))
        for k, shape in enumerate(scene.shapes):
            X = shape.X
            s.add_mesh_simple(f"/robot/body{shape.body}/shape{k}", np.asarray(shape.vertices, dtype=np.float32),
                              np.asarray(shape.faces, dtype=np.uint32), color=_rgb(shape.rgba),
                              opacity=None if shape.rgba[3] >= 1 else float(shape.rgba[3]),
                              flat_shading=False, wxyz=_wxyz(X[:3, :3]), position=X[:3, 3])
        self.markers = {}
        if frames:
            self.markers["frames"] = [(b, s.add_frame(f"/robot/body{b}/frame", axes_length=1.2 * L,
                                                      axes_radius=0.06 * L)) for b in range(scene.n + 1)]
            if scene.tool is not None:
                T = scene.tool
                self.markers["tool"] = [(scene.n, s.add_frame(f"/robot/body{scene.n}/tool", axes_length=2 * L,
                                                              axes_radius=0.08 * L, wxyz=_wxyz(T[:3, :3]),
                                                              position=T[:3, 3]))]
        if com:
            self.markers["com"] = [(i, s.add_icosphere(f"/robot/body{i}/com", radius=0.3 * L, color=_COM_RGB,
                                                       position=link.com))
                                   for i, link in enumerate(scene.chain.links, start=1) if link.mass > 0]
        self._controls()
        self._apply(self._q)
        self._aim()

    def _aim(self) -> None:
        self.camera = initial_camera(self.scene, self._q)
        cam = self._server.initial_camera
        cam.fov = self.camera["fov"]
        cam.look_at = tuple(self.camera["look_at"])
        cam.up = tuple(self.camera["up"])
        cam.position = tuple(self.camera["position"])

    def _controls(self) -> None:
        gui = self._server.gui
        self._sliders = []
        self._time_slider = None
        if self.run is None:
            with gui.add_folder("joints"):
                for i, link in enumerate(self.scene.chain.links):
                    lo, hi = self._range(i)
                    slider = gui.add_slider(printable(f"q{i + 1} {link.name}", limit=40), min=lo, max=hi,
                                            step=(hi - lo) / 1000, initial_value=float(np.clip(self._q[i], lo, hi)))
                    slider.on_update(lambda event, i=i: event.client is not None      # a user's move, not ours
                                     and self._slider_moved(i, event.target.value))
                    self._sliders.append(slider)
            return
        t = self.run.t
        with gui.add_folder("playback"):
            self._time_slider = gui.add_slider("time (s)", min=float(t[0]), max=float(t[-1]),
                                               step=max(float(t[-1] - t[0]) / 2000, 1e-9),
                                               initial_value=float(t[0]))
            self._time_slider.on_update(lambda event: event.client is not None
                                        and self._show_time(event.target.value, from_slider=True))
            play = gui.add_button("play")
            pause = gui.add_button("pause")
            speed = gui.add_number("speed (x real time)", initial_value=1.0, min=0.01, max=MAX_SPEED, step=0.01)
            play.on_click(lambda _: self.play())
            pause.on_click(lambda _: self.pause())
            speed.on_update(lambda event: self._set_speed(event.target.value))

    def _range(self, i: int) -> tuple[float, float]:
        link = self.scene.chain.links[i]
        limits = self._limits[i] if i < len(self._limits) else None
        if limits is not None:
            return limits
        if link.kind == "revolute":
            return -math.pi, math.pi
        reach = 10 * self.scene.length
        return -reach, reach

    # -- the pose -------------------------------------------------------------
    def _apply(self, q) -> None:
        T = self.scene.body_transforms(q)
        with self._lock, self._server.atomic():
            for handle, Ti in zip(self._bodies, T):
                handle.wxyz = _wxyz(Ti[:3, :3])
                handle.position = Ti[:3, 3]
            self._q = np.array(q, dtype=float)

    def _slider_moved(self, i: int, value) -> None:
        q = self._q.copy()
        q[i] = float(value)
        self._apply(q)

    @property
    def q(self) -> np.ndarray:
        """The joint values shown, shape (n,)."""
        return self._q.copy()

    def set_q(self, q) -> None:
        """Show the robot at *q* (shape (n,), finite); stops a playback."""
        q = self.scene.check_q(q)
        with self._lock:
            self._playing = False
            self._apply(q)
            for slider, value in zip(self._sliders, q):
                slider.value = float(np.clip(value, slider.min, slider.max))

    @property
    def time(self) -> float | None:
        """The run's time shown (None without a run)."""
        return self._time

    def q_at(self, t: float) -> np.ndarray:
        """The run's q at time *t* (clipped to the run), interpolated linearly between samples."""
        run = self.run
        if run is None:
            raise KrondynError("q_at: this view has no run")
        t = float(np.clip(t, run.t[0], run.t[-1]))
        k = int(np.searchsorted(run.t, t, side="right")) - 1
        k = min(max(k, 0), len(run.t) - 2) if len(run.t) > 1 else 0
        if len(run.t) == 1:
            return run.q[0].copy()
        w = (t - run.t[k]) / (run.t[k + 1] - run.t[k])
        return (1 - w) * run.q[k] + w * run.q[k + 1]

    def set_time(self, t: float) -> None:
        """Show the run's state at time *t* (s; clipped to the run)."""
        if self.run is None:
            raise KrondynError("set_time: this view has no run")
        t = float(t)
        if not math.isfinite(t):
            raise OptionError(f"t: must be finite, got {t}")
        self._show_time(t)

    def _show_time(self, t: float, from_slider: bool = False) -> None:
        run = self.run
        t = float(np.clip(t, run.t[0], run.t[-1]))
        self._time = t
        self._apply(self.q_at(t))
        if not from_slider and self._time_slider is not None:
            self._time_slider.value = t

    def play(self) -> None:
        """Play the run from the time shown (from the start once it has ended), looping."""
        if self.run is None:
            raise KrondynError("play: this view has no run")
        if self._time is not None and self._time >= self.run.t[-1]:
            self._time = float(self.run.t[0])
        self._playing = True

    def pause(self) -> None:
        """Stop the playback at the time shown."""
        with self._lock:
            self._playing = False

    @property
    def playing(self) -> bool:
        return self._playing

    def _set_speed(self, value) -> None:
        value = float(value)
        if math.isfinite(value) and 0 < value <= MAX_SPEED:
            self._speed = value

    def _playback(self) -> None:
        last = time.monotonic()
        while not self._closed.wait(_FRAME_SECONDS):
            now = time.monotonic()
            with self._lock:
                if self._playing:
                    t = self._time + (now - last) * self._speed
                    if t > self.run.t[-1]:
                        t = float(self.run.t[0])
                    self._show_time(t)
            last = now

    # -- the server -----------------------------------------------------------
    def close(self) -> None:
        """Stop the server (idempotent)."""
        if self._closed.is_set():
            return
        self._closed.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        with contextlib.redirect_stdout(io.StringIO()):
            self._server.stop()

    @property
    def closed(self) -> bool:
        return self._closed.is_set()

    def wait(self, timeout: float | None = None) -> None:
        """Serve until *timeout* seconds have passed (None: until Ctrl-C), then close."""
        try:
            self._closed.wait(timeout)
        finally:
            self.close()

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self.closed else self.url
        return f"<krondyn Viewer of {printable(self.scene.name, limit=60)}: {state}>"

    def _repr_html_(self) -> str:
        url = html.escape(self.url, quote=True)
        return (f'<iframe src="{url}" width="100%" height="520" style="border:1px solid #ddd" '
                f'title="krondyn view"></iframe><div><a href="{url}" target="_blank">{url}</a></div>')


def view(robot, run=None, *, q=None, frames: bool = False, com: bool = False, host: str = "127.0.0.1",
         port: int = 8080, block: bool = False, package_dirs=(), geometry: str = "auto",
         quiet: bool = False) -> Viewer:
    """Open an interactive 3-D view of *robot* in the browser.

    Parameters
    ----------
    robot : Robot, str or path-like
        A robot (:func:`krondyn.load`), or what :func:`krondyn.load` takes. Every parameter
        must have a value.
    run : Run, str or path-like, optional
        A run to play back (:func:`krondyn.io.runs.read_run`: ``krondyn simulate --output DIR``
        writes ``DIR/run.csv``); its q has shape (N, n).
    q : array_like, shape (n,), optional, keyword-only
        The pose shown first (default: the run's first sample, else :func:`home_pose`).
    frames : bool, keyword-only
        Draw every link frame T_0_i (x red, y green, z blue), the base and the tool frame.
    com : bool, keyword-only
        Draw the centres of mass (links with mass).
    host : str, keyword-only
        The address served on (default ``127.0.0.1``: this machine only).
    port : int, keyword-only
        The port (default 8080; 0: any free port; a busy port: the next free one, see :attr:`Viewer.url`).
    block : bool, keyword-only
        Serve until Ctrl-C before returning (the handle is then closed).
    package_dirs : iterable of path-like, keyword-only
        Where ``package://`` meshes are looked for (:func:`krondyn.viz.scene.resolve_mesh_path`).
    geometry : {"auto", "visuals", "links"}, keyword-only
        The URDF's visuals or link geometry (:func:`krondyn.viz.scene.build_scene`).
    quiet : bool, keyword-only
        Do not print the URL.

    Returns
    -------
    Viewer

    Raises
    ------
    KrondynError
        viser is not installed (with the install line), a parameter has no value, the run does
        not fit the robot, a bad *q*, *port*, or a *host* that does not resolve or is not this
        machine's (:class:`~krondyn.errors.OptionError`).

    Warns
    -----
    MeshWarning
        A URDF mesh that cannot be found or read (drawn as a primitive).
    """
    from ..robot import Robot
    from .scene import build_scene

    host, port = check_address(host, port)
    if not isinstance(robot, Robot):
        from ..io.loader import load
        robot = load(robot)
    if robot.free_symbols:
        raise KrondynError(f"{robot.source}: parameters: {robot.describe_missing()}")
    if run is not None:
        from ..io.runs import Run, read_run
        if not isinstance(run, Run):
            run = read_run(run, robot)
        elif run.q.ndim != 2 or run.q.shape[1] != robot.n:
            raise KrondynError(f"{run.source}: q: expected shape (N, {robot.n}), got {run.q.shape}")
        if run.samples < 2:
            raise KrondynError(f"{run.source}: a run to play back needs at least 2 samples, got {run.samples}")
        if not np.all(np.abs(run.q) <= MAX_Q):
            raise KrondynError(f"{run.source}: q: values must lie within ±{MAX_Q:g} (rad or m)")
    viser = _import_viser()
    check_bindable(host)
    scene = build_scene(robot, geometry=geometry, package_dirs=package_dirs)
    if q is None:
        q = run.q[0] if run is not None else home_pose(robot)
    q = scene.check_q(q)
    with contextlib.redirect_stdout(io.StringIO()):
        server = viser.ViserServer(host=host, port=port, label=printable(f"krondyn: {robot.name}", limit=60),
                                   verbose=False)
    try:
        viewer = Viewer(server, scene, run, q, frames=frames, com=com, host=host, limits=_limits_of(robot))
    except BaseException:
        with contextlib.redirect_stdout(io.StringIO()):
            server.stop()
        raise
    if not quiet:
        print(f"krondyn: the view of {printable(robot.name, limit=80)} is at {viewer.url}", flush=True)
    if block:
        try:
            viewer.wait()
        except KeyboardInterrupt:
            pass                            # Ctrl-C ends the blocking view; the handle is closed
    return viewer


def _limits_of(robot) -> list:
    out = []
    for link in robot.links:
        limits = getattr(link, "limits", None)
        position = getattr(limits, "position", None) if limits is not None else None
        try:
            lo, hi = (float(position[0]), float(position[1])) if position is not None else (None, None)
        except (TypeError, ValueError, RuntimeError):
            lo = hi = None
        out.append((lo, hi) if lo is not None and math.isfinite(lo) and math.isfinite(hi) and lo < hi else None)
    return out
