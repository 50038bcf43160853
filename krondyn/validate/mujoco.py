"""The robot as a MuJoCo model (an independent plant), from generated MJCF.

:func:`mjcf` writes one nested ``<body>`` per link (``pos``/``quat`` from
``tip_{i-1} · origin_i``), a ``hinge`` or ``slide`` joint along ``axis_i``
(no damping, no limits, ``armature`` = G² Jm), and an ``<inertial>`` with
the link's mass, centre of mass and inertia moved into the body frame by
``tip_i`` (given as its principal moments ``diaginertia`` and the principal
axes ``quat``, computed here with ``numpy.linalg.eigh``). Contacts are
disabled, gravity is the robot's, the integrator is RK4.

Floating bases: :func:`to_mujoco` and :func:`from_mujoco` convert states between krondyn's
(Pinocchio's free-flyer) layout and MuJoCo's free joint (quaternion w first, linear velocity in
the world frame; ``docs/conventions.md``, "Floating bases"); the plant takes a floating robot through them
(its base a body with a ``<freejoint/>``, every state converted on the way in and out).

Two ways to move it:

* as a dynamics engine (:class:`MujocoPlant` has the plant protocol:
  ``qdd`` is ``mj_forward``'s ``qacc`` for ``qfrc_applied = tau``), inside
  :func:`krondyn.simulate` — "MuJoCo forward dynamics, integrated by DOP853";
* with MuJoCo's own stepping, :meth:`MujocoPlant.rollout` — ``mj_step`` with
  the RK4 integrator at a fixed ``timestep``. There the torque is set either
  at every RK4 stage (``mjcb_control`` reads the stage time, so a
  time-varying feedforward keeps RK4's 4th order) or once per step and held
  (zero-order hold, 1st order in the step).

MuJoCo refuses bodies whose mass or principal moments are below ``mjMINVAL``
(1e-15) or whose moments break the triangle inequality. :class:`MujocoPlant`
checks that first and raises :class:`~krondyn.validate.PlantError` naming the
link; ``regularize=True`` instead changes exactly those numbers (minimally)
and records what it changed in ``regularization`` — it never does so unasked.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from . import PlantError, batch, chain_numbers, joint_placement, require

__all__ = ["MujocoPlant", "mjcf", "mujoco_order", "inertia_problems", "regularized_chain", "MJMINVAL",
           "route_mujoco_warnings",
           "MujocoState", "FreeFlyerState", "to_mujoco", "from_mujoco"]


def route_mujoco_warnings(report) -> None:
    """Send MuJoCo's warnings to ``report(text)`` instead of its default handler, which appends
    them to ``MUJOCO_LOG.TXT`` in the working directory.

    A process-wide setting (MuJoCo has one warning handler), so the library never calls it; the
    ``krondyn`` command line does, before it builds a MuJoCo plant, with a handler that prints
    ``krondyn: warning: MuJoCo: ...`` lines.
    """
    _mujoco().set_mju_user_warning(lambda text: report(str(text).strip()))

#: MuJoCo's smallest mass / principal moment of a moving body
MJMINVAL = 1e-15


def _mujoco():
    return require("mujoco", "MuJoCo (PyPI package 'mujoco')")


def _principal(link):
    """Principal moments (ascending) and axes (columns, det +1) of link i's inertia, in link frame i."""
    w, V = np.linalg.eigh(link.inertia)
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    return w, V


def inertia_problems(chain) -> list[tuple[int, str]]:
    """What MuJoCo would reject, per link: [(index, message), ...]."""
    out = []
    for i, link in enumerate(chain.links):
        w, _ = _principal(link)
        msgs = []
        if link.mass < MJMINVAL:
            msgs.append(f"mass {link.mass:g} kg is below MuJoCo's minimum {MJMINVAL:g}")
        if w[0] < MJMINVAL:
            msgs.append(f"principal moment {w[0]:g} kg m^2 is below MuJoCo's minimum {MJMINVAL:g}")
        if w[0] + w[1] < w[2]:
            msgs.append(f"principal moments ({w[0]:g}, {w[1]:g}, {w[2]:g}) kg m^2 break the triangle "
                        f"inequality ({w[0]:g} + {w[1]:g} < {w[2]:g})")
        if msgs:
            out.append((i, "; ".join(msgs)))
    return out


def regularized_chain(chain, eps: float = 1e-9):
    """The smallest change that MuJoCo accepts, and a list of what changed.

    Per offending link: mass → max(mass, eps); principal moments (a ≤ b ≤ c)
    with a + b < c → a and b each raised by (c − a − b)/2; every moment at
    least eps. Principal axes, centre of mass and everything else stay.
    """
    links, changes = [], []
    for i, link in enumerate(chain.links):
        w, V = _principal(link)
        mass = link.mass
        new_w = w.copy()
        if new_w[0] + new_w[1] < new_w[2]:
            deficit = new_w[2] - new_w[0] - new_w[1]
            new_w[0] += deficit / 2
            new_w[1] += deficit / 2
        new_w = np.maximum(new_w, eps)
        if new_w[0] + new_w[1] < new_w[2]:      # eps raised only a, keep a + b >= c
            new_w[1] = new_w[2] - new_w[0]
        new_mass = max(mass, eps)
        parts = []
        if new_mass != mass:
            parts.append(f"mass {mass:g} → {new_mass:g} kg")
        if not np.array_equal(new_w, w):
            parts.append(f"principal moments ({', '.join(f'{x:g}' for x in w)}) → "
                         f"({', '.join(f'{x:g}' for x in new_w)}) kg m^2")
        if parts:
            inertia = V @ np.diag(new_w) @ V.T
            inertia = (inertia + inertia.T) / 2
            inertia.setflags(write=False)
            link = replace(link, mass=new_mass, inertia=inertia)
            changes.append(f"link {i + 1} ({link.name}): " + ", ".join(parts))
        links.append(link)
    return replace(chain, links=tuple(links)), tuple(changes)


def _f(x: float) -> str:
    return repr(float(x)) if x != 0 else "0"


def _vec(v) -> str:
    return " ".join(_f(x) for x in v)


def _quat(R) -> np.ndarray:
    mujoco = _mujoco()
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R, dtype=float).ravel())
    return quat


def mjcf(chain, *, timestep: float = 1e-4, name: str | None = None, base=None) -> str:
    """MJCF text of a :class:`~krondyn.validate.ChainNumbers` (module docstring).

    A tree nests each link's body in its parent's, the children in link order (MuJoCo numbers the
    joints depth first in the order of the file: :func:`mujoco_order`). *base*: a floating base
    body, ``(mass, com (3,), inertia (3, 3))`` in the base frame (:func:`krondyn.chain.base_numbers`),
    written as a body ``base`` with a ``<freejoint/>`` that every link hangs from; the gravity is
    then in the world frame.
    """
    from xml.sax.saxutils import quoteattr

    model_name = name or chain.name or "robot"
    lines = [f"<mujoco model={quoteattr(model_name)}>",
             '  <compiler angle="radian" inertiafromgeom="false" balanceinertia="false" autolimits="false"/>',
             f'  <option timestep="{_f(timestep)}" integrator="RK4" gravity="{_vec(chain.gravity)}">',
             '    <flag contact="disable" energy="enable"/>',
             "  </option>",
             "  <worldbody>"]
    indent = "    "
    if base is not None:
        lines.append(f'{indent}<body name="base" pos="0 0 0">')
        lines.append(f'{indent}  <freejoint name="root"/>')
        lines.append(_inertial_line(indent + "  ", np.eye(4), base[0], base[1], base[2]))
        indent += "  "
    if chain.parents:
        _tree_bodies(chain, lines, indent)
    else:
        for i, link in enumerate(chain.links):
            _open_body(chain, i, joint_placement(chain, i), lines, indent)
            indent += "  "
        for i in range(chain.n):
            indent = indent[:-2]
            lines.append(f"{indent}</body>")
    if base is not None:
        lines.append(f"{indent[:-2]}</body>")
    lines += ["  </worldbody>", "</mujoco>", ""]
    return "\n".join(lines)


def _inertial_line(indent, tip, mass, com, inertia) -> str:
    """The ``<inertial>`` of a body whose mass data are given in the frame *tip* of the body frame."""
    w, V = np.linalg.eigh(inertia)
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    c = tip[:3, :3] @ com + tip[:3, 3]
    axes = tip[:3, :3] @ V
    return (f'{indent}<inertial pos="{_vec(c)}" quat="{_vec(_quat(axes))}" mass="{_f(mass)}" '
            f'diaginertia="{_vec(w)}"/>')


def _open_body(chain, i, placement, lines, indent) -> None:
    """Link i's ``<body>`` (left open), its joint and its inertial, at *placement* in the parent body."""
    link = chain.links[i]
    P = placement
    lines.append(f'{indent}<body name="link{i + 1}" pos="{_vec(P[:3, 3])}" quat="{_vec(_quat(P[:3, :3]))}">')
    kind = "hinge" if link.kind == "revolute" else "slide"
    lines.append(f'{indent}  <joint name="joint{i + 1}" type="{kind}" pos="0 0 0" axis="{_vec(link.axis)}" '
                 f'damping="0" armature="{_f(link.armature)}" frictionloss="0" stiffness="0" limited="false"/>')
    tip = link.tip
    com = tip[:3, :3] @ link.com + tip[:3, 3]
    w, V = _principal(link)
    axes = tip[:3, :3] @ V
    lines.append(f'{indent}  <inertial pos="{_vec(com)}" quat="{_vec(_quat(axes))}" mass="{_f(link.mass)}" '
                 f'diaginertia="{_vec(w)}"/>')


def _children(chain) -> dict:
    out: dict = {}
    for i, p in enumerate(chain.parents):
        out.setdefault(p, []).append(i)
    return out


def _tree_bodies(chain, lines, indent, parent=None) -> None:
    """The bodies below *parent* (None: the base), depth first, each placed at tip_λ(i) · origin_i."""
    for i in _children(chain).get(parent, []):
        link = chain.links[i]
        placement = (np.eye(4) if parent is None else chain.links[parent].tip) @ link.origin
        _open_body(chain, i, placement, lines, indent)
        _tree_bodies(chain, lines, indent + "  ", i)
        lines.append(f"{indent}</body>")


def mujoco_order(chain) -> tuple[int, ...]:
    """The link (joint) indices in MuJoCo's order for :func:`mjcf`'s model: depth first, children in
    link order (:func:`krondyn.chain.depth_first_order`) — the identity for a chain and for a tree
    numbered as Pinocchio numbers a URDF."""
    from ..chain import depth_first_order
    return depth_first_order(chain)


# --- floating bases: Pinocchio's free-flyer ⇄ MuJoCo's free joint ----------------------------------

@dataclass(frozen=True)
class MujocoState:
    """A floating robot's state in MuJoCo's layout (a ``<freejoint/>`` first, then the joints).

    qpos = [p_WB, quaternion **w, x, y, z**, joints]; qvel = [linear velocity of the body origin in
    the **world** frame, angular velocity in the **body** frame, joint rates]; qacc their time
    derivative; qfrc the generalized force (force in the world frame, torque in the body frame —
    what ``qfrc_applied`` takes). None where not converted.
    """
    qpos: np.ndarray
    qvel: np.ndarray | None = None
    qacc: np.ndarray | None = None
    qfrc: np.ndarray | None = None


@dataclass(frozen=True)
class FreeFlyerState:
    """The same state in krondyn's (Pinocchio's free-flyer) layout: q = [p_WB, quaternion x, y, z, w,
    joints], v = [linear, angular velocity in the base frame, joint rates], a = dv/dt, tau the
    generalized force (the wrench on the base in the base frame first)."""
    q: np.ndarray
    v: np.ndarray | None = None
    a: np.ndarray | None = None
    tau: np.ndarray | None = None


def _checked(x, name, width=None):
    from ..errors import StateError
    arr = np.asarray(x, dtype=float)
    if arr.ndim not in (1, 2) or arr.shape[-1] < (width or 0):
        raise StateError(f"{name}: expected shape (nq,) or (N, nq) with the free joint first, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise StateError(f"{name}: not finite (NaN or infinity)")
    return arr


def _rotation(quat_xyzw, name):
    from ..configuration import QUATERNION_TOLERANCE
    from ..errors import StateError
    from ..lie import quat_to_matrix
    norm = np.linalg.norm(quat_xyzw, axis=-1)
    if np.any(np.abs(norm - 1) > QUATERNION_TOLERANCE):
        raise StateError(f"{name}: the quaternion has norm {float(np.atleast_1d(norm).flat[np.argmax(np.abs(norm - 1))]):.12g}, "
                         f"not 1 within {QUATERNION_TOLERANCE:g} (docs/conventions.md, 'Floating bases')")
    return quat_to_matrix(quat_xyzw)


def _pair(first, second, width, name):
    """Both arrays checked to the same number of entries past the free joint's."""
    second = _checked(second, name, width)
    if second.shape[-1] != first.shape[-1] - 1:
        from ..errors import StateError
        raise StateError(f"{name}: expected {first.shape[-1] - 1} entries (one fewer than the configuration's), "
                         f"got {second.shape[-1]}")
    return second


def to_mujoco(q, v=None, *, a=None, tau=None) -> MujocoState:
    r"""Convert a floating robot's state from krondyn's (Pinocchio's) layout to MuJoCo's.

    With R = R_WB of the base: the quaternion goes w-first; :math:`v^W = R\,v_B`,
    :math:`\omega` unchanged; :math:`\dot v^W = R\,(a_B + \omega 	imes v_B)`; the force
    :math:`f^W = R\,f_B`, the torque unchanged (so the power τᵀv is the same in both).

    Parameters
    ----------
    q : array_like, shape (7 + n,) or (N, 7 + n)
        Its quaternion of unit norm within 1e-9 (the quaternion rule).
    v, a, tau : array_like, shape (6 + n,) or (N, 6 + n), optional, *a* and *tau* keyword-only

    Returns
    -------
    MujocoState
    """
    q = _checked(q, "q", 7)
    R = _rotation(q[..., 3:7], "q")
    qpos = np.concatenate([q[..., :3], q[..., 6:7], q[..., 3:6], q[..., 7:]], -1)
    qvel = qacc = qfrc = None
    rot = lambda x: np.einsum("...ij,...j->...i", R, x)          # noqa: E731
    if v is not None:
        v = _pair(q, v, 6, "v")
        qvel = np.concatenate([rot(v[..., :3]), v[..., 3:]], -1)
    if a is not None:
        if v is None:
            from ..errors import StateError
            raise StateError("a: converting an acceleration needs the velocity v")
        a = _pair(q, a, 6, "a")
        qacc = np.concatenate([rot(a[..., :3] + np.cross(v[..., 3:6], v[..., :3])), a[..., 3:]], -1)
    if tau is not None:
        tau = _pair(q, tau, 6, "tau")
        qfrc = np.concatenate([rot(tau[..., :3]), tau[..., 3:]], -1)
    return MujocoState(qpos, qvel, qacc, qfrc)


def from_mujoco(qpos, qvel=None, *, qacc=None, qfrc=None) -> FreeFlyerState:
    """Convert a floating robot's state from MuJoCo's layout to krondyn's (Pinocchio's): the
    inverse of :func:`to_mujoco`.

    Parameters
    ----------
    qpos : array_like, shape (7 + n,) or (N, 7 + n)
        Its quaternion (w, x, y, z) of unit norm within 1e-9.
    qvel, qacc, qfrc : array_like, shape (6 + n,) or (N, 6 + n), optional

    Returns
    -------
    FreeFlyerState
    """
    qpos = _checked(qpos, "qpos", 7)
    q = np.concatenate([qpos[..., :3], qpos[..., 4:7], qpos[..., 3:4], qpos[..., 7:]], -1)
    R = _rotation(q[..., 3:7], "qpos")
    rot_t = lambda x: np.einsum("...ji,...j->...i", R, x)        # noqa: E731
    v = a = tau = None
    if qvel is not None:
        qvel = _pair(qpos, qvel, 6, "qvel")
        v = np.concatenate([rot_t(qvel[..., :3]), qvel[..., 3:]], -1)
    if qacc is not None:
        if v is None:
            from ..errors import StateError
            raise StateError("qacc: converting an acceleration needs the velocity qvel")
        qacc = _pair(qpos, qacc, 6, "qacc")
        a = np.concatenate([rot_t(qacc[..., :3]) - np.cross(v[..., 3:6], v[..., :3]), qacc[..., 3:]], -1)
    if qfrc is not None:
        qfrc = _pair(qpos, qfrc, 6, "qfrc")
        tau = np.concatenate([rot_t(qfrc[..., :3]), qfrc[..., 3:]], -1)
    return FreeFlyerState(q, v, a, tau)


def _check_base(robot, base) -> None:
    """A floating base body MuJoCo can take (mass and principal moments above mjMINVAL, the
    triangle inequality), else a :class:`PlantError` naming it."""
    m, _, inertia = base
    w = np.linalg.eigvalsh(inertia)
    msgs = []
    if m < MJMINVAL:
        msgs.append(f"mass {m:g} kg is below MuJoCo's minimum {MJMINVAL:g} (a massless base)")
    elif w[0] < MJMINVAL or w[0] + w[1] < w[2] * (1 - 1e-12):
        msgs.append(f"principal moments ({w[0]:g}, {w[1]:g}, {w[2]:g}) kg m^2 are not a rigid body's")
    if msgs:
        raise PlantError(f"{robot.source}: MuJoCo cannot take the floating base body ({robot.base.name}): "
                         f"{'; '.join(msgs)}")


class MujocoPlant:
    """M, C q̇, g and forward dynamics of a robot, computed by MuJoCo.

    The plant protocol of :func:`krondyn.simulate` (``n``, ``robot``, ``M``,
    ``g``, ``Cqd``, ``bias``, ``qdd``, ``potential``; q of shape (n,) or
    (N, n)), plus :meth:`rollout` for MuJoCo's own RK4 stepping. MuJoCo has
    no C matrix, only C q̇. A tree nests its bodies as :func:`mjcf` writes them, and every state
    goes through MuJoCo's joint order (:func:`mujoco_order`) and back.

    A floating robot's base is a body with a ``<freejoint/>``; the plant then takes and returns
    krondyn's (Pinocchio's) layout — ``nq = n + 7``, ``nv = n + 6``, q = [p_WB, quaternion
    (x, y, z, w), joints], v = [v_B, ω_B, joint rates], τ the wrench on the base in the base frame
    then the joint torques — converting every state with :func:`to_mujoco` / :func:`from_mujoco`:
    M is nv × nv (Tᵀ M_mj T with qvel = T v, T = diag(R_WB, I, I)), ``qdd`` is v̇ (MuJoCo's qacc
    converted: see :meth:`qdd` for why it is not simply rotated).

    Parameters
    ----------
    robot : Robot
    timestep : float, keyword-only
        ``<option timestep>`` for :meth:`rollout` (default 1e-4 s).
    regularize : bool or float, keyword-only
        False (default): a link MuJoCo cannot take raises PlantError.
        True or a float eps: change the offending numbers minimally (see
        :func:`regularized_chain`) and list the changes in ``regularization``.
        A floating base body MuJoCo cannot take is always an error.
    """
    name = "mujoco"
    description = "MuJoCo mj_forward (qacc), integrated by scipy solve_ivp"

    def __init__(self, robot, *, timestep: float = 1e-4, regularize: bool | float = False):
        self.mujoco = _mujoco()
        self.robot = robot
        if robot.has_mimic:
            raise PlantError(f"{robot.source}: the MuJoCo plant does not take mimic joints (MuJoCo couples joints "
                             "by soft equality constraints, not exactly); use the Pinocchio plant, or load "
                             "with --no-mimic (mimic=False)")
        self.original_chain = chain_numbers(robot, tree=True)
        problems = inertia_problems(self.original_chain)
        self.regularization: tuple[str, ...] = ()
        chain = self.original_chain
        if problems:
            if regularize is False:
                details = "; ".join(f"link {i + 1} ({chain.links[i].name}): {msg}" for i, msg in problems)
                raise PlantError(f"{robot.source}: MuJoCo cannot take this robot as it is: {details}. "
                                 "krondyn does not change a robot's numbers unasked; pass regularize=True "
                                 "(CLI: --regularize) to raise them minimally, and see the reported effect "
                                 "on M, C qd, g")
            eps = 1e-9 if regularize is True else float(regularize)
            chain, self.regularization = regularized_chain(chain, eps)
        self.chain = chain
        self.n = chain.n
        self.floating = bool(robot.floating)
        self.base = None
        if self.floating:
            from ..chain import base_numbers
            self.base = base_numbers(robot)
            _check_base(robot, self.base)
            self.nq, self.nv = self.n + 7, self.n + 6
        order = mujoco_order(chain)
        self._order = None if order == tuple(range(self.n)) else np.array(order)
        self.timestep = float(timestep)
        self.xml = mjcf(chain, timestep=self.timestep, base=self.base)
        try:
            self.model = self.mujoco.MjModel.from_xml_string(self.xml)
        except ValueError as exc:
            raise PlantError(f"{robot.source}: MuJoCo rejected the generated model: "
                             f"{str(exc).splitlines()[0]}") from None
        self.data = self.mujoco.MjData(self.model)

    # --- MuJoCo's joint order (a tree's bodies depth first) ---------------------------------------

    def _to_mj(self, x, head):
        """Joint entries (after *head* base entries) from krondyn's order to MuJoCo's."""
        if self._order is None:
            return x
        return np.concatenate([x[:head], x[head:][self._order]])

    def _index(self, head) -> np.ndarray:
        """x_krondyn = x_mujoco[index] (the joints after *head* base entries)."""
        return np.concatenate([np.arange(head), head + np.argsort(self._order)])

    def _from_mj(self, x, head):
        if self._order is None:
            return x
        return x[self._index(head)]

    def _set(self, q, qd=None, tau=None):
        d = self.data
        d.qpos[:] = self._to_mj(q, 0)
        d.qvel[:] = 0.0 if qd is None else self._to_mj(qd, 0)
        d.qfrc_applied[:] = 0.0 if tau is None else self._to_mj(tau, 0)
        d.ctrl[:] = 0.0
        self.mujoco.mj_forward(self.model, d)
        return d

    def _set_floating(self, q, v=None, tau=None) -> MujocoState:
        """Set krondyn's (q, v, τ) of a floating robot, converted, and run ``mj_forward``."""
        if v is None:
            v = np.zeros(self.nv)
        mj = to_mujoco(q, v, tau=tau)
        d = self.data
        d.qpos[:] = self._to_mj(mj.qpos, 7)
        d.qvel[:] = self._to_mj(mj.qvel, 6)
        d.qfrc_applied[:] = 0.0 if tau is None else self._to_mj(mj.qfrc, 6)
        d.ctrl[:] = 0.0
        self.mujoco.mj_forward(self.model, d)
        return mj

    @batch
    def M(self, q):
        """M(q) from MuJoCo's ``mj_fullM`` (armature included), as a dense matrix; on a floating
        base Tᵀ M_mj T, T = diag(R_WB, I, I) (K = ½ qvelᵀ M_mj qvel with qvel = T v)."""
        if self.floating:
            return self._floating_M(q)
        d = self._set(q)
        M = np.zeros((self.n, self.n))
        self.mujoco.mj_fullM(self.model, d, M)
        return self._permuted_matrix(M, 0)

    def _permuted_matrix(self, M, head):
        if self._order is None:
            return M
        index = self._index(head)
        return M[np.ix_(index, index)]

    def _floating_M(self, q):
        from ..lie import quat_to_matrix
        self._set_floating(q)
        M = np.zeros((self.nv, self.nv))
        self.mujoco.mj_fullM(self.model, self.data, M)
        M = self._permuted_matrix(M, 6)
        T = np.eye(self.nv)
        T[:3, :3] = quat_to_matrix(q[3:7])
        return T.T @ M @ T

    @batch
    def bias(self, q, qd):
        """``qfrc_bias`` = C(q, q̇) q̇ + g(q) (on a floating base: τ(q, v, 0), below)."""
        if self.floating:
            return self._floating_tau(q, qd, np.zeros(self.nv))
        return self._from_mj(self._set(q, qd).qfrc_bias.copy(), 0)

    @batch
    def g(self, q):
        """g(q): ``qfrc_bias`` at q̇ = 0."""
        if self.floating:
            return self._floating_tau(q, np.zeros(self.nv), np.zeros(self.nv))
        return self._from_mj(self._set(q).qfrc_bias.copy(), 0)

    @batch
    def Cqd(self, q, qd):
        """C(q, q̇) q̇ = bias(q, q̇) − bias(q, 0)."""
        if self.floating:
            z = np.zeros(self.nv)
            return self._floating_tau(q, qd, z) - self._floating_tau(q, z, z)
        b = self._set(q, qd).qfrc_bias.copy()
        return self._from_mj(b - self._set(q).qfrc_bias, 0)

    @batch
    def tau(self, q, qd, qdd):
        """Inverse dynamics M q̈ + C q̇ + g (``mj_inverse``)."""
        if self.floating:
            return self._floating_tau(q, qd, qdd)
        d = self.data
        d.qpos[:], d.qvel[:], d.qacc[:] = self._to_mj(q, 0), self._to_mj(qd, 0), self._to_mj(qdd, 0)
        self.mujoco.mj_inverse(self.model, d)
        return self._from_mj(d.qfrc_inverse.copy(), 0)

    def _floating_tau(self, q, v, a):
        mj = to_mujoco(q, v, a=a)
        d = self.data
        d.qpos[:], d.qvel[:], d.qacc[:] = (self._to_mj(x, h) for x, h in ((mj.qpos, 7), (mj.qvel, 6), (mj.qacc, 6)))
        self.mujoco.mj_inverse(self.model, d)
        return from_mujoco(mj.qpos, mj.qvel, qfrc=self._from_mj(d.qfrc_inverse.copy(), 6)).tau

    @batch
    def qdd(self, q, qd, tau):
        r"""Forward dynamics: ``qacc`` of ``mj_forward`` with ``qfrc_applied = tau``.

        On a floating base, v̇ from MuJoCo's qacc by :func:`from_mujoco`. Why not Rᵀ qacc: MuJoCo
        integrates qvel += h·qacc (``mj_Euler``; RK4 combines the same qacc), so qacc is the time
        derivative of qvel's own components: for the free joint d/dt of
        :math:`v^W = R\,v_B` (world frame) and of :math:`\omega_B` (body frame). Pinocchio's v̇ is the
        derivative of :math:`[v_B, \omega_B]`, the base-frame components. With
        :math:`\dot R = R\,\hat\omega_B`,

        .. math::
           \dot v^W = \dot R\,v_B + R\,\dot v_B = R\,(\omega_B 	imes v_B + \dot v_B)
           \quad\Rightarrow\quad \dot v_B = R^T \dot v^W - \omega_B 	imes v_B,

        while :math:`\dot\omega_B` is MuJoCo's angular qacc itself (the same components). The
        term ω_B × v_B is what a mere rotation of qacc would miss
        (``tests/test_floating_sim.py`` checks it against finite differences of a MuJoCo run).
        """
        if self.floating:
            mj = self._set_floating(q, qd, tau)
            return from_mujoco(mj.qpos, mj.qvel, qacc=self._from_mj(self.data.qacc.copy(), 6)).a
        return self._from_mj(self._set(q, qd, tau).qacc.copy(), 0)

    @batch
    def potential(self, q):
        """Potential energy from MuJoCo's ``energy[0]`` (gravity only: no springs; the base body
        included on a floating base)."""
        if self.floating:
            self._set_floating(q)
            return float(self.data.energy[0])
        return float(self._set(q).energy[0])

    def friction(self, qd):
        """The plant has no friction: zeros."""
        return np.zeros_like(np.asarray(qd, dtype=float))

    def regularization_effect(self, count: int = 20, seed: int = 0) -> dict:
        """How much the regularisation changed M, C q̇ and g (max abs differences).

        Computed with Pinocchio models of the original and the regularised
        numbers at *count* seeded random states (q in [−π, π], q̇ in [−2, 2]);
        all zeros when nothing was changed.
        """
        from .pinocchio import PinocchioPlant, build_model

        if not self.regularization:
            return {"M": 0.0, "Cqd": 0.0, "g": 0.0, "M_scale": 0.0, "Cqd_scale": 0.0, "g_scale": 0.0}
        a = PinocchioPlant(self.robot)
        b = PinocchioPlant(self.robot)
        b.model = build_model(self.chain, floating_base=self.base)
        b.data = b.model.createData()
        rng = np.random.default_rng(seed)
        out = dict.fromkeys(("M", "Cqd", "g", "M_scale", "Cqd_scale", "g_scale"), 0.0)
        space = None
        if self.floating:
            from ..configuration import ConfigurationSpace
            space = ConfigurationSpace(self.n, floating=True)
        for _ in range(count):
            if space is None:
                q, qd = rng.uniform(-np.pi, np.pi, self.n), rng.uniform(-2, 2, self.n)
            else:
                q, qd = space.random_configuration(rng), rng.uniform(-2, 2, self.nv)
            for key, fa, fb in (("M", a.M(q), b.M(q)), ("Cqd", a.Cqd(q, qd), b.Cqd(q, qd)), ("g", a.g(q), b.g(q))):
                out[key] = max(out[key], float(np.abs(fa - fb).max()))
                out[key + "_scale"] = max(out[key + "_scale"], float(np.abs(fa).max()))
        return out

    def _theirs(self, q, v):
        """krondyn's (q, v) as MuJoCo's (qpos, qvel), in MuJoCo's joint order."""
        if not self.floating:
            return self._to_mj(q, 0), self._to_mj(v, 0)
        mj = to_mujoco(q, v)
        return self._to_mj(mj.qpos, 7), self._to_mj(mj.qvel, 6)

    def _ours(self, qpos, qvel):
        """MuJoCo's (qpos, qvel) as krondyn's (q, v)."""
        if not self.floating:
            return self._from_mj(qpos, 0), self._from_mj(qvel, 0)
        state = from_mujoco(self._from_mj(qpos, 7), self._from_mj(qvel, 6))
        return state.q, state.v

    def _force(self, q, tau):
        """krondyn's generalized force τ at q as MuJoCo's ``qfrc_applied``."""
        if not self.floating:
            return self._to_mj(tau, 0) if self._order is not None else tau
        return self._to_mj(to_mujoco(q, tau=np.asarray(tau, dtype=float)).qfrc, 6)

    def rollout(self, torque, t_span, q0, qd0, *, sample_every: float = 1e-3,
                stage_torque: bool = True):
        """Simulate with MuJoCo's own stepping (``mj_step``, RK4, ``timestep``).

        On a floating base the states and torques are krondyn's layout (q0 (nq,), v0 (nv,),
        ``torque(t, q, v)`` of shape (nv,)), converted at every stage; MuJoCo integrates its own
        free joint (position in the world frame, quaternion by the body angular velocity).

        Parameters
        ----------
        torque : callable ``torque(t, q, qd) -> tau``
        t_span : (t0, t1); t1 − t0 should be a multiple of ``timestep``
        q0, qd0 : array_like, shape (n,) (floating: (nq,), (nv,))
        sample_every : float
            Sample interval (rounded to a multiple of the timestep).
        stage_torque : bool
            True: set ``qfrc_applied`` at every RK4 stage from the stage's time
            and state (``mjcb_control``). False: once per step, held.

        Returns
        -------
        krondyn.simulate.SimulationResult
        """
        import time

        from ..sim.integrate import result_from_samples

        mujoco = self.mujoco
        m, d = self.model, mujoco.MjData(self.model)
        t0, t1 = (float(x) for x in t_span)
        dt = self.timestep
        steps = int(round((t1 - t0) / dt))
        every = max(1, int(round(sample_every / dt)))
        qpos0, qvel0 = self._theirs(np.asarray(q0, float), np.asarray(qd0, float))
        d.qpos[:], d.qvel[:], d.time = qpos0, qvel0, t0
        nq, nv = (self.nq, self.nv) if self.floating else (self.n, self.n)
        first = self._ours(d.qpos.copy(), d.qvel.copy())
        T, Q, QD = [t0], [first[0]], [first[1]]
        failure: list = []

        def applied(time_, data):
            q, v = self._ours(data.qpos.copy(), data.qvel.copy())
            return self._force(q, torque(time_, q, v))

        def control(model, data):
            try:
                if not failure:
                    data.qfrc_applied[:] = applied(data.time, data)
            except BaseException as exc:      # raised again after mj_step
                failure.append(exc)

        start = time.monotonic()
        previous = mujoco.get_mjcb_control() if hasattr(mujoco, "get_mjcb_control") else None
        message, success = "reached the end of the run", True
        try:
            if stage_torque:
                mujoco.set_mjcb_control(control)
            for k in range(1, steps + 1):
                if not stage_torque:
                    d.qfrc_applied[:] = applied(d.time, d)
                mujoco.mj_step(m, d)
                if failure:
                    raise failure[0]
                if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
                    success, message = False, f"simulation stopped: the MuJoCo state is not finite at t = {d.time:.6g}"
                    break
                if k % every == 0 or k == steps:
                    T.append(t0 + k * dt)
                    q, v = self._ours(d.qpos.copy(), d.qvel.copy())
                    Q.append(q)
                    QD.append(v)
        finally:
            mujoco.set_mjcb_control(previous)
        how = "torque at every RK4 stage" if stage_torque else "torque held over each step"
        return result_from_samples(self, torque, np.array(T), np.array(Q).reshape(-1, nq), np.array(QD).reshape(-1, nv),
                        success=success, status=0 if success else -1, message=message, nfev=steps * 4,
                        plant="mujoco-rk4" if stage_torque else "mujoco-rk4-hold",
                        method=f"MuJoCo mj_step RK4, timestep {dt:g} s, {how}",
                        wall=time.monotonic() - start)

