r"""Spatial algebra over SymEngine expressions: the building blocks of the recursions.

3-vectors are lists of three expressions, rotations 3×3 lists of rows, symmetric 3×3
tensors the six entries (xx, yy, zz, xy, xz, yz) (the URDF order, ``docs/conventions.md``).
Spatial (Plücker) vectors are pairs [angular; linear] (Featherstone's order). Every
function returns new lists of plain expressions; nothing is recorded on a tape (the callers
— :mod:`krondyn.codegen.spatial`, :mod:`krondyn.codegen.derivatives`,
:mod:`krondyn.codegen.taskspace` — name the steps they want kept with ``Tape.let`` /
``Tape.vec``). The sums start from ``Integer(0)`` so that the expressions, and so the
generated code, are the same whichever module builds them.

>>> import symengine as se
>>> x, y = se.symbols("x y")
>>> cross([1, 0, 0], [0, 1, 0])
[0, 0, 1]
>>> dot([x, y, 0], [x, y, 1])
x**2 + y**2
"""
from __future__ import annotations

import symengine as se

__all__ = ["mat", "mul_R", "mul_Rv", "transpose", "compose", "cross", "dot", "add", "scale", "sym_mv", "sym_full",
           "rodrigues", "SpatialInertia", "crm", "crf", "omega_cross", "quaternion_rows",
           "rotate_back"]


def mat(t, f):
    """Rotation (3×3 lists) and translation (3) of a 4×4 transform tuple *t*, each entry through *f*."""
    R = [[f(t[r][c]) for c in range(3)] for r in range(3)]
    p = [f(t[r][3]) for r in range(3)]
    return R, p


def mul_R(A, B):
    """The 3×3 product A B."""
    return [[sum((A[r][k] * B[k][c] for k in range(3)), se.Integer(0)) for c in range(3)] for r in range(3)]


def mul_Rv(A, v):
    """The product A v of a 3×3 matrix and a 3-vector."""
    return [sum((A[r][k] * v[k] for k in range(3)), se.Integer(0)) for r in range(3)]


def transpose(A):
    """Aᵀ of a 3×3 matrix."""
    return [list(r) for r in zip(*A)]


def compose(Ra, pa, Rb, pb):
    """(Ra, pa)·(Rb, pb): the rotation and translation of the composed transform."""
    return mul_R(Ra, Rb), [e + pa[r] for r, e in enumerate(mul_Rv(Ra, pb))]


def cross(a, b):
    """a × b."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a, b):
    """a · b (any length)."""
    return sum((x * y for x, y in zip(a, b)), se.Integer(0))


def add(a, b):
    """a + b, entry by entry."""
    return [x + y for x, y in zip(a, b)]


def scale(a, s):
    """s a."""
    return [x * s for x in a]


def sym_mv(J, w):
    """J w for a symmetric 3×3 J given as (xx, yy, zz, xy, xz, yz)."""
    xx, yy, zz, xy, xz, yz = J
    return [xx * w[0] + xy * w[1] + xz * w[2],
            xy * w[0] + yy * w[1] + yz * w[2],
            xz * w[0] + yz * w[1] + zz * w[2]]


def sym_full(J):
    """The full 3×3 rows of a symmetric tensor given as (xx, yy, zz, xy, xz, yz)."""
    xx, yy, zz, xy, xz, yz = J
    return [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]


def rodrigues(axis, c, s):
    """Rotation by the angle with cosine *c* and sine *s* about the unit *axis* (eq. 15's
    elementary rotations are the coordinate-axis cases), entries expanded."""
    x, y, z = axis
    K = [[0, -z, y], [z, 0, -x], [-y, x, 0]]
    aa = [[x * x, x * y, x * z], [y * x, y * y, y * z], [z * x, z * y, z * z]]
    return [[se.sympify(c * int(r == k) + s * K[r][k] + (1 - c) * aa[r][k]).expand()
             for k in range(3)] for r in range(3)]


class SpatialInertia:
    r"""A spatial inertia about the world origin.

    .. math:: I = \begin{bmatrix} \bar J & h\times \\ -h\times & m 1 \end{bmatrix}

    Attributes
    ----------
    m : Expr
        Mass.
    h : list of Expr, length 3
        First moment m p_C.
    J : list of Expr, length 6
        Rotational inertia about the origin, (xx, yy, zz, xy, xz, yz).
    """

    def __init__(self, m, h, J):
        self.m, self.h, self.J = m, h, J

    def apply(self, w, u):
        """I [w; u] = [J̄ w + h × u; m u + w × h]."""
        return add(sym_mv(self.J, w), cross(self.h, u)), add(scale(u, self.m), cross(w, self.h))


def crm(omega, nu, w, u):
    """[ω; ν] ×  [w; u] (motion cross product) = [ω × w; ν × w + ω × u]."""
    return cross(omega, w), add(cross(nu, w), cross(omega, u))


def crf(omega, nu, n, f):
    """[ω; ν] ×* [n; f] (force cross product) = [ω × n + ν × f; ω × f]."""
    return add(cross(omega, n), cross(nu, f)), cross(omega, f)


def omega_cross(w, Jf):
    """The 3×3 product ω× J̄ (column c is ω × J̄[:, c]) of a vector and full 3×3 rows *Jf*."""
    X = [[None] * 3 for _ in range(3)]
    for c in range(3):
        col = cross(w, [Jf[0][c], Jf[1][c], Jf[2][c]])
        for r in range(3):
            X[r][c] = col[r]
    return X


def quaternion_rows(quat):
    """The rows of the rotation R(q) of a unit quaternion q = (x, y, z, w), its four entries given
    as numbers, arrays or expressions of any kind (the floating base's front, NumPy, JAX, CasADi)."""
    x, y, z, w = quat
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def rotate_back(quat, g):
    r"""R(q)ᵀ g for a unit quaternion q = (x, y, z, w) and a 3-vector g, entries of any kind
    (numbers, arrays, expressions): R(u, w)ᵀ = R(−u, w), so R(q)ᵀ g = g + w t − u × t with
    t = −2 u × g (15 products, not the 36 of R's entries). The one formula of a floating base's
    gravity in the base frame g_B = R_WBᵀ g_W: the front, the exports' kernels and the C
    extension's ``get_configuration`` (``templates/common.c``, the same operations in the same
    order) compute it so."""
    x, y, z, w = quat
    gx, gy, gz = g
    tx, ty, tz = 2 * (z * gy - y * gz), 2 * (x * gz - z * gx), 2 * (y * gx - x * gy)
    return [gx + w * tx - (y * tz - z * ty), gy + w * ty - (z * tx - x * tz), gz + w * tz - (x * ty - y * tx)]
