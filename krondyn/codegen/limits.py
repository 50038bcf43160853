"""The bounds of code generation that every backend applies (``docs/security.md``)."""
from __future__ import annotations

from ..errors import LimitError, printable

__all__ = ["MAX_SOURCE_BYTES", "MAX_JOINTS", "check_source_size", "check_joint_count"]

#: most bytes of generated source (C, or the NumPy backend's Python) for one model: about
#: 100 links by the spatial method (a 7-joint arm: 0.15 MB; 40 joints: 1.7 MB)
MAX_SOURCE_BYTES = 8_000_000
#: most joints of a generated model: its straight-line code grows about as n^1.5 (2 MB of C at
#: 50 joints, ~6 MB at 100; 20 s of compiler CPU time at 50), so a longer chain is refused
#: before any code is generated
MAX_JOINTS = 100


def check_source_size(size: int, language: str) -> None:
    """Raise :class:`~krondyn.errors.LimitError` if *size* bytes of generated *language*
    source exceed :data:`MAX_SOURCE_BYTES` (a compiler would take many minutes)."""
    if size > MAX_SOURCE_BYTES:
        raise LimitError(f"the generated {language} source is {size / 1e6:.1f} MB, more than the limit of "
                         f"{MAX_SOURCE_BYTES / 1e6:.0f} MB: use method='spatial' (not 'closed-form'), fewer "
                         "runtime parameters (free=), or fewer links (a shorter chain, URDF --tip); "
                         "see docs/security.md")


def check_joint_count(n: int, robot_name: str) -> None:
    """Raise :class:`~krondyn.errors.LimitError` (before any generation) if a robot of *n*
    joints is over :data:`MAX_JOINTS`: its unrolled code would take many minutes to generate
    and compile (a 200-link chain: ~16 MB of C)."""
    if n > MAX_JOINTS:
        raise LimitError(f"robot {printable(robot_name, 60)!r} has {n} joints, more than the {MAX_JOINTS} of krondyn's "
                         f"generated (unrolled) kernels, whose code grows as n^1.5 (~{_mb_estimate(n):.0f} MB here): "
                         "model a shorter chain (URDF --tip), or use a recursive-algorithm library such as "
                         "Pinocchio for this robot; see docs/codegen.md")


def _mb_estimate(n: int) -> float:
    """Megabytes of C of an n-joint chain (fitted on random chains: 2.0 MB at n = 50, operations
    growing as n^1.45 from n = 7 to 50; docs/benchmarks.md)."""
    return 2.0 * (n / 50) ** 1.5
