"""The task-space and derivative kernels, built on first use.

:func:`krondyn.compile` builds only M, C, g, τ, q̈ (the main module), so that
it stays as fast as before. The first call of ``fk``, ``jacobian``,
``jacobian_dot_qd``, ``tau_derivatives``, ``qdd_derivatives`` or ``linearize``
on a model builds a second module — a C extension or a NumPy module like the
first, from the programs of :mod:`krondyn.codegen.taskspace` and
:mod:`krondyn.codegen.spatial` (``kin``, ``M``, ``tau``, ``friction`` and
``dtau``, :func:`krondyn.codegen.derivatives.rnea_derivatives`) — and caches it on disk under its
own key (the main key + ``part=extra``), so that later processes load it in
milliseconds. It is built like the main module — the part ``"extra"`` of
:func:`krondyn.codegen.backend.build_part`; this module says only what it holds.
"""
from __future__ import annotations

from .derivatives import spatial_derivative_programs
from .taskspace import taskspace_programs

__all__ = ["extra_programs"]


def extra_programs(prepared, *, cse: bool = True) -> dict:
    """The programs of the extra module (name → Program): ``kin``, ``M``,
    ``tau``, ``friction``, ``dtau`` (:func:`~krondyn.codegen.derivatives.spatial_derivative_programs`), ``fk``, ``fkd`` (:mod:`krondyn.codegen.taskspace`)."""
    from .mimic import mimic_programs
    robot, free = prepared.robot, prepared.free
    if robot.floating:          # the derivatives in z and v (codegen/derivatives.py); no mimic joints
        from .derivatives import floating_derivative_programs
        return floating_derivative_programs(robot, free, cse=cse) | taskspace_programs(robot, free, cse=cse)

    def build(r):
        programs = {k: v for k, v in spatial_derivative_programs(r, free, cse=cse).items()
                    if k in ("kin", "M", "tau", "friction", "dtau")}
        programs.update(taskspace_programs(r, free, cse=cse))
        return programs
    return mimic_programs(robot, build)           # mimic joints: projected (codegen/mimic.py)
