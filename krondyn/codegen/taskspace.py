r"""Task-space programs: forward kinematics, joint axes and their rates, in the base frame.

``fk`` (q, p → …) writes, in this order:

* the link frames T_0_i, i = 1 … n (paper eq. 15; on a tree
  T_0_i = T_0_{λ(i)} · origin_i · motion_i · tip_i, each computed once), then the tool frame
  T_0_tool = T_0_n · T_n_tool (:attr:`krondyn.robot.Robot.tool`, on link n — on a tree the
  last link in depth-first order, so ``"tool"`` names a frame there only as the robot declares
  it; name the link otherwise), then the named frames of :attr:`krondyn.robot.Robot.frames`
  in their order (T_0_i · X, X the frame's fixed transform; frame n + 2 + k is the k-th):
  12 numbers each, the rotation row-major then the origin;
* the joint axes z_j (unit vectors, 3 each) and a point o_j on each axis (3
  each), j = 1 … n, in the base frame.

``fkd`` (q, q̇, p → …) writes the same, then the rates ż_j and ȯ_j (3 each),
the derivatives along q̇ by :func:`krondyn.codegen.derivatives.forward_derivatives`.

The backends assemble from these the geometric Jacobian of the origin of a
frame at p on link i (eq. 23–24 in the base frame, Pinocchio's
LOCAL_WORLD_ALIGNED, rows [linear; angular]), columns j ∈ κ(i) (the joints that support
link i, :func:`support_table`; j ≤ i on a chain), the others 0:

.. math:: J_j = \begin{bmatrix} z_j \times (p - o_j) \\ z_j \end{bmatrix}
   \text{ (revolute)}, \qquad \begin{bmatrix} z_j \\ 0 \end{bmatrix} \text{ (prismatic)},

and :math:`\dot J \dot q = \sum_{j \le i} \dot q_j \begin{bmatrix} \dot z_j \times (p - o_j) + z_j \times (\dot p - \dot o_j) \\ \dot z_j\end{bmatrix}`
(revolute; prismatic: :math:`[\dot z_j; 0]`) with :math:`\dot p = J_{1:3}\,\dot q`.
"""
from __future__ import annotations

import symengine as se

from ..robot import JointType, Robot
from ..symbolic.transforms import matmul4
from .algebra import add, compose, mat, mul_R, mul_Rv, rodrigues, scale
from .derivatives import forward_derivatives
from .program import Program, Tape, input_symbols
from .spatial import _identity, joint_origin, joint_step, program_symbols

__all__ = ["taskspace_programs", "FRAME_SIZE", "support_table", "frame_numbers"]

#: numbers per frame in the output of ``fk``: rotation (row-major) then origin
FRAME_SIZE = 12


def support_table(robot: Robot) -> tuple[tuple[bool, ...], ...]:
    """Per frame f = 1 … n + 1 + k (the links, the tool on link n, then the k named frames of
    :attr:`Robot.frames <krondyn.robot.Robot.frames>`, each its link's row), per joint j: whether
    joint j moves frame f (j ∈ κ(f)) — the Jacobian's columns that are not 0. The backends read it
    as ``SUPPORT[f - 1][j]``; its length is the number of frames the ``fk`` program writes.

    >>> import krondyn
    >>> support_table(krondyn.load("planar2r"))
    ((True, False), (True, True), (True, True))
    """
    rows = [tuple(j in robot.support(i) for j in range(robot.n)) for i in range(robot.n)]
    shift = 0
    if robot.floating:          # the base's six columns (taskspace_programs): frames 1..6, then the links
        base = [tuple(j <= k for j in range(6)) + (False,) * robot.n for k in range(6)]
        rows = base + [(True,) * 6 + r for r in rows]
        shift = 6
    still = base[-1] if robot.floating else (False,) * robot.n     # what moves a frame on the base
    # (a robot with mimic joints has its frames' rows only for the layout: its frames come from
    # the full robot's model, CompiledModel._mimic_frames)
    named = [still if fr.link is None or robot.has_mimic else rows[shift + fr.link] for fr in robot.frames]
    return tuple(rows + [rows[-1]] + named)


def frame_numbers(robot: Robot) -> tuple[tuple[str, int], ...]:
    """(name, frame number of the ``fk`` program) of every named frame, then of every link: the
    names a backend's link argument takes besides ``"tool"``, a frame's first (its name wins over
    a link's, as in :meth:`krondyn.codegen.front.CompiledModel.fk`).

    >>> import krondyn
    >>> frame_numbers(krondyn.load("planar2r"))
    (('link1', 1), ('link2', 2))
    """
    shift = 6 if robot.floating else 0          # a floating base's six pseudo-frames come first
    nv = robot.n + shift
    named = tuple((fr.name, nv + 2 + k) for k, fr in enumerate(robot.frames))
    return named + tuple((lk.name, shift + i + 1) for i, lk in enumerate(robot.links))


def taskspace_programs(robot: Robot, free: tuple[str, ...], *, cse: bool = True) -> dict[str, Program]:
    """The programs ``fk`` and ``fkd`` of *robot* (layouts in the module text).

    Parameters
    ----------
    robot : Robot
        Folded (:func:`krondyn.codegen.prepare.prepare`).
    free : tuple of str
    cse : bool

    Returns
    -------
    dict of str → Program
    """
    n, m = robot.n, len(free)
    syms = input_symbols(robot.nv, m)
    q, qd, _, _, f = program_symbols(robot, free)
    tape = Tape("s")
    vec = tape.vec
    frames, z, o, E = [], [], [], []
    if robot.floating:
        # in the base frame, the free-flyer's six columns: prismatic along e_k (v_B), then revolute
        # about e_k through the origin (ω_B), their frames the base's; the joints' rates are q̇ =
        # v[6:] (J̇ v of these kernels leaves out the base's own turning: codegen/floating.py)
        Rb, pb = _identity()
        for k in range(6):
            frames.append((Rb, pb))
            z.append(Rb[k % 3])
            o.append(pb)
        qd = qd[6:]
    for i, link in enumerate(robot.links):
        p = robot.parents[i]
        R_P, p_P = _identity() if p is None else E[p]
        R_W, p_W, _, zi, R_E, p_E = joint_step(tape, f, joint_origin(robot, i), link, q[i], R_P, p_P)
        E.append((R_E, p_E))
        z.append(zi)
        o.append(p_W)
        R_t, p_t = mat(link.tip, f)
        R_i, p_i = compose(R_E, p_E, R_t, p_t)
        frames.append(([vec(row) for row in R_i], vec(p_i)))
    # the tool frame: E_n · (tip_n · tool), on link n (the last link; on a tree the last in
    # depth-first order)
    R_K, p_K = mat(matmul4(robot.links[-1].tip, robot.tool), f)
    R_T, p_T = compose(*E[-1], R_K, p_K)
    frames.append(([vec(row) for row in R_T], vec(p_T)))
    # the named frames (Robot.frames, in order): T_0_frame = T_0_i · X, X fixed (from link i's
    # frame E_i · tip_i; or from the base)
    for frame in robot.frames:
        R_X, p_X = mat(frame.transform, f)
        if frame.link is None:
            R_F, p_F = R_X, p_X
        else:
            R_t, p_t = mat(matmul4(robot.links[frame.link].tip, frame.transform), f)
            R_F, p_F = compose(*E[frame.link], R_t, p_t)
        frames.append(([vec(row) for row in R_F], vec(p_F)))
    out_T = [e for R, p in frames for e in [x for row in R for x in row] + list(p)]
    out_z = [e for v in z for e in v]
    out_o = [e for v in o for e in v]
    fk = tape.program("fk", [("T", out_T), ("z", out_z), ("o", out_o)], syms, cse=cse)
    seeds = {q[k]: [qd[k]] for k in range(n)}
    rates = forward_derivatives(tape, out_z + out_o, seeds, 1)
    out_zd = [r[0] for r in rates[:len(out_z)]]
    out_od = [r[0] for r in rates[len(out_z):]]
    fkd = tape.program("fkd", [("T", out_T), ("z", out_z), ("o", out_o), ("zd", out_zd), ("od", out_od)],
                       syms, cse=cse)
    return {"fk": fk, "fkd": fkd}
