"""The paper's Section 5 formulas, eqs (56)-(70), exactly as printed.

Source: Le Ngoc Truc, Nguyen Van Quyen, Nguyen Phung Quang (2020), "Dynamic
model with a new formulation of Coriolis/centrifugal matrix for robot
manipulators", Journal of Computer Science and Cybernetics 36(1), Section 5
(the three-link arm of Figure 2 / Table 1, taken from Murray, Li & Sastry
1994, p. 172).

Every entry below is a literal transcription of the printed formula,
*including the paper's misprints* -- nothing has been corrected.  The point is
that a test can compare each printed entry with krondyn's derivation (or with
the independent plain-SymPy derivation in ``tests/paper_reference.py``) and
flag exactly the entries the paper got wrong, instead of silently agreeing
with a "fixed" copy.  Known misprints found that way (see ``MISPRINTS``):

* (56) ``T_0_3``: the x/y position entries read ``c1 (l1 c2 + c2 s2 l2)`` and
  ``s1 (l1 c2 + c2 s2 l2)``; the correct ones have ``c23 l2`` in place of
  ``c2 s2 l2``.
* (67) ``C13``: prints ``2 l1 s2 m3 r2`` inside the bracket; the correct
  coefficient is ``l1 s2 m3 r2`` (as in its mirror entry ``C31``).
* (70) ``(Mdot - 2C)_12`` and ``(Mdot - 2C)_13``: print ``I3yy - I3zz``
  where ``I3yy - I3xx`` is correct (the ``C`` entries of (67) have
  ``I3xx``).  The error is ``(I3xx - I3zz) sin(2 (q2 + q3)) qd1``, which is
  not zero for the numbers of (71) either (I3xx = 7.9e-3, I3zz = 20.2e-3).

Names follow the robot file ``krondyn/robots/paper-3link.yaml``: joint
variables ``q1..q3``, rates ``qd1..qd3``, lengths ``l0, l1, l2``, centroid
distances ``r0, r1, r2``, masses ``m1..m3``, principal inertias about the
centroid ``I1xx .. I3zz``, gravity ``g``.  The symbols carry no assumptions,
so they are equal to ``sympy.sympify`` of krondyn's SymEngine symbols.  The
paper's abbreviations ``s_i, c_i, s_ij, c_ij`` (``sin(q_i)``,
``cos(q_i + q_j)``, ...) are SymPy expressions here, not symbols.

Public names
------------
PRINTED : dict[str, sympy.Expr | sympy.ImmutableMatrix]
    key -> the printed value (4x4 / 3x3 / 3x1 matrices or scalars).
EQUATION : dict[str, str]
    key -> the equation number it is printed in, e.g. ``"(56)"``.
NOTES : dict[str, str]
    key -> how an ambiguous piece of the source text was read.  The source is
    an OCR/LaTeX rendering of the PDF; the key ``"Table 1"`` documents the
    missing DH entries.
MISPRINTS : dict[str, str]
    key -> short description of the known misprint in that printed entry
    (the entries that disagree with an independent derivation).
"""

import sympy as sp

__all__ = [
    "PRINTED",
    "EQUATION",
    "NOTES",
    "MISPRINTS",
    "Q",
    "QD",
    "PARAMETERS",
]

# --------------------------------------------------------------------------
# Symbols (names as in krondyn/robots/paper-3link.yaml)
# --------------------------------------------------------------------------
q1, q2, q3 = sp.symbols("q1 q2 q3")
qd1, qd2, qd3 = sp.symbols("qd1 qd2 qd3")
l0, l1, l2 = sp.symbols("l0 l1 l2")
r0, r1, r2 = sp.symbols("r0 r1 r2")
m1, m2, m3 = sp.symbols("m1 m2 m3")
I1xx, I1yy, I1zz = sp.symbols("I1xx I1yy I1zz")
I2xx, I2yy, I2zz = sp.symbols("I2xx I2yy I2zz")
I3xx, I3yy, I3zz = sp.symbols("I3xx I3yy I3zz")
g = sp.symbols("g")

Q = (q1, q2, q3)
QD = (qd1, qd2, qd3)
PARAMETERS = (
    l0, l1, l2, r0, r1, r2, m1, m2, m3,
    I1xx, I1yy, I1zz, I2xx, I2yy, I2zz, I3xx, I3yy, I3zz, g,
)

# Abbreviations of the paper (text after eq. 56): s_i = sin(q_i),
# c_i = cos(q_i), s_ij = sin(q_i + q_j), c_ij = cos(q_i + q_j).
s1, s2, s3 = sp.sin(q1), sp.sin(q2), sp.sin(q3)
c1, c2, c3 = sp.cos(q1), sp.cos(q2), sp.cos(q3)
s12, c12 = sp.sin(q1 + q2), sp.cos(q1 + q2)
s13, c13 = sp.sin(q1 + q3), sp.cos(q1 + q3)
s23, c23 = sp.sin(q2 + q3), sp.cos(q2 + q3)

M = sp.ImmutableMatrix  # short alias for the tables below

PRINTED = {}
EQUATION = {}
NOTES = {}
MISPRINTS = {}


def _put(eq, **entries):
    """Record printed entries together with their equation number."""
    for key, value in entries.items():
        PRINTED[key] = value
        EQUATION[key] = eq


# --------------------------------------------------------------------------
# (56) homogeneous transformations T_i^0
# --------------------------------------------------------------------------
_put(
    "(56)",
    T_0_1=M([
        [c1, 0, -s1, 0],
        [s1, 0, c1, 0],
        [0, -1, 0, l0],
        [0, 0, 0, 1],
    ]),
    T_0_2=M([
        [c1 * c2, -c1 * s2, -s1, l1 * c1 * c2],
        [s1 * c2, -s1 * s2, c1, l1 * s1 * c2],
        [-s2, -c2, 0, l0 - l1 * s2],
        [0, 0, 0, 1],
    ]),
    T_0_3=M([
        # printed: c1(l1 c2 + c2 s2 l2) and s1(l1 c2 + c2 s2 l2) -- sic
        [c1 * c23, -c1 * s23, -s1, c1 * (l1 * c2 + c2 * s2 * l2)],
        [s1 * c23, -s1 * s23, c1, s1 * (l1 * c2 + c2 * s2 * l2)],
        [-s23, -c23, 0, l0 - l1 * s2 - l2 * s23],
        [0, 0, 0, 1],
    ]),
)
MISPRINTS["T_0_3"] = (
    "entries (1,4) and (2,4) print 'c2 s2 l2' where 'c23 l2' is correct: "
    "p_3^0 = [c1 (l1 c2 + l2 c23), s1 (l1 c2 + l2 c23), l0 - l1 s2 - l2 s23]"
)
NOTES["T_0_3"] = (
    "The source text reads 'c_{1}(l_{1}c_{2} + c_{2}s_{2}l_{2})' and "
    "'s_{1}(l_{1}c_{2} + c_{2}s_{2}l_{2})'; transcribed literally as "
    "c1*(l1*c2 + c2*s2*l2).  Whether the misprint is in the paper itself or "
    "an OCR corruption of 'c_{23}l_{2}' cannot be told from the text file; "
    "the (3,4) entry 'l0 - l1 s2 - l2 s23' is printed correctly."
)

# --------------------------------------------------------------------------
# (57) rotation matrices R_i^0
# --------------------------------------------------------------------------
_put(
    "(57)",
    R_0_1=M([
        [c1, 0, -s1],
        [s1, 0, c1],
        [0, -1, 0],
    ]),
    R_0_2=M([
        [c1 * c2, -c1 * s2, -s1],
        [s1 * c2, -s1 * s2, c1],
        [-s2, -c2, 0],
    ]),
    R_0_3=M([
        [c1 * c23, -c1 * s23, -s1],
        [s1 * c23, -s1 * s23, c1],
        [-s23, -c23, 0],
    ]),
)

# --------------------------------------------------------------------------
# (58) angular velocities omega_i, expressed in frame i
# --------------------------------------------------------------------------
_put(
    "(58)",
    omega_1=M([0, -qd1, 0]),
    omega_2=M([-s2 * qd1, -c2 * qd1, qd2]),
    omega_3=M([-s23 * qd1, -c23 * qd1, qd2 + qd3]),
)

# --------------------------------------------------------------------------
# (59) rotational Jacobians J_Ri = d omega_i / d qd
# --------------------------------------------------------------------------
_put(
    "(59)",
    J_R_1=M([
        [0, 0, 0],
        [-1, 0, 0],
        [0, 0, 0],
    ]),
    J_R_2=M([
        [-s2, 0, 0],
        [-c2, 0, 0],
        [0, 1, 0],
    ]),
    J_R_3=M([
        [-s23, 0, 0],
        [-c23, 0, 0],
        [0, 1, 1],
    ]),
)

# --------------------------------------------------------------------------
# (60) centroids in the link frames (inputs of the model, not results)
# --------------------------------------------------------------------------
_put(
    "(60)",
    r_C_1=M([0, l0 - r0, 0]),
    r_C_2=M([r1 - l1, 0, 0]),
    r_C_3=M([r2 - l2, 0, 0]),
)

# --------------------------------------------------------------------------
# (61) centroids in the base frame p_Ci^0
# --------------------------------------------------------------------------
_put(
    "(61)",
    p_C0_1=M([0, 0, r0]),
    p_C0_2=M([r1 * c1 * c2, r1 * s1 * c2, l0 - r1 * s2]),
    p_C0_3=M([
        (c2 * l1 + c23 * r2) * c1,
        (c2 * l1 + c23 * r2) * s1,
        l0 - l1 * s2 - r2 * s23,
    ]),
)

# --------------------------------------------------------------------------
# (62) translational Jacobians J_Ti^0 = d p_Ci^0 / d q
# --------------------------------------------------------------------------
_put(
    "(62)",
    J_T0_1=sp.ImmutableMatrix.zeros(3, 3),
    J_T0_2=M([
        [-s1 * c2 * r1, -c1 * s2 * r1, 0],
        [c1 * c2 * r1, -s1 * s2 * r1, 0],
        [0, -c2 * r1, 0],
    ]),
    J_T0_3=M([
        [-s1 * (c2 * l1 + c23 * r2), -c1 * (l1 * s2 + r2 * s23), -c1 * s23 * r2],
        [c1 * (c2 * l1 + c23 * r2), -s1 * (l1 * s2 + r2 * s23), -s1 * s23 * r2],
        [0, -c2 * l1 - c23 * r2, -c23 * r2],
    ]),
)

# --------------------------------------------------------------------------
# (64)-(65) generalized inertia matrix M
# --------------------------------------------------------------------------
_put(
    "(64)",
    M11=(
        I3yy * c23**2 + I3xx * s23**2 + I2xx * s2**2 + I1yy
        + (m2 * r1**2 + I2yy) * c2**2 + m3 * (r2 * c23 + l1 * c2) ** 2
    ),
    M22=2 * l1 * m3 * r2 * c3 + (l1**2 + r2**2) * m3 + m2 * r1**2 + I3zz + I2zz,
)
_put(
    "(65)",
    M33=m3 * r2**2 + I3zz,
    M12=sp.Integer(0),
    M21=sp.Integer(0),
    M13=sp.Integer(0),
    M31=sp.Integer(0),
    M23=l1 * m3 * r2 * c3 + m3 * r2**2 + I3zz,
    M32=l1 * m3 * r2 * c3 + m3 * r2**2 + I3zz,
)
NOTES["M11"] = (
    "The M11 and M22 lines carry no tag in the text file; the tag (64) is "
    "printed after M22, the tag (65) after M23, and M33, M12 = M21 = 0, "
    "M13 = M31 = 0 sit between them.  M11, M22 are filed under (64), the rest "
    "under (65)."
)
NOTES["M21"] = "Printed as 'M12 = M21 = 0'; likewise M31 from 'M13 = M31 = 0'."
NOTES["M32"] = "Printed as 'M23 = M32 = l1 m3 r2 c3 + m3 r2^2 + I3zz'."

# --------------------------------------------------------------------------
# (67) Coriolis/centrifugal matrix C of (52)/(66)
# --------------------------------------------------------------------------
_A3 = m3 * r2**2 + I3yy - I3xx          # recurring bracket of link 3
_A2 = l1**2 * m3 + m2 * r1**2 - I2xx + I2yy  # recurring bracket of links 2, 3
_put(
    "(67)",
    C11=(
        -(_A3 * (qd2 + qd3) * s23 + m3 * r2 * l1 * (2 * qd2 + qd3) * s2) * c23
        - _A2 * c2 * s2 * qd2
        - l1 * m3 * r2 * s3 * (qd2 + qd3)
    ),
    C12=-(
        (_A3 * s23 + 2 * l1 * s2 * m3 * r2) * c23
        + _A2 * c2 * s2
        + l1 * m3 * r2 * s3
    ) * qd1,
    # printed with 2 l1 s2 m3 r2 -- sic (C31 has l1 s2 m3 r2)
    C13=-((_A3 * s23 + 2 * l1 * s2 * m3 * r2) * c23 + l1 * m3 * r2 * s3) * qd1,
    C21=(
        (_A3 * s23 + 2 * l1 * s2 * m3 * r2) * c23
        + _A2 * c2 * s2
        + l1 * m3 * r2 * s3
    ) * qd1,
    C22=-l1 * m3 * r2 * s3 * qd3,
    C23=-l1 * m3 * r2 * s3 * (qd2 + qd3),
    C31=((_A3 * s23 + l1 * s2 * m3 * r2) * c23 + l1 * m3 * r2 * s3) * qd1,
    C32=l1 * m3 * r2 * s3 * qd2,
    C33=sp.Integer(0),
)
MISPRINTS["C13"] = (
    "prints '2 l1 s2 m3 r2' inside the bracket; the correct coefficient is "
    "'l1 s2 m3 r2' (C13 = -C31 here, and C31 is printed correctly); "
    "printed minus true = -l1 m3 r2 s2 c23 qd1"
)
NOTES["C11"] = (
    "The text file has '... - (l1^2 m3 + m2 r1^2 - I2xx + I2yy) c_{2s2} qd2 "
    "...'; 'c_{2s2}' is an OCR glitch for 'c_2 s_2' (the same bracket is "
    "followed by 'c_2 s_2' in C12 and C21)."
)

# --------------------------------------------------------------------------
# (68) potential energy, (69) gravity vector
# --------------------------------------------------------------------------
_put(
    "(68)",
    P=g * (l0 * m2 + l0 * m3 + m1 * r0 - (l1 * m3 + m2 * r1) * s2 - m3 * r2 * s23),
)
_put(
    "(69)",
    g=M([
        0,
        -(l1 * m3 + m2 * r1) * g * c2 - m3 * r2 * g * c23,
        -m3 * r2 * g * c23,
    ]),
)

# --------------------------------------------------------------------------
# (70) entries of Mdot - 2C (skew symmetry check)
# --------------------------------------------------------------------------
_B3 = m3 * r2**2 + I3yy - I3zz  # sic: (67) has I3yy - I3xx here
_MD12 = 2 * (
    (_B3 * s23 + 2 * l1 * s2 * m3 * r2) * c23
    + _A2 * c2 * s2
    + l1 * m3 * r2 * s3
) * qd1
_MD13 = 2 * ((_B3 * s23 + l1 * s2 * m3 * r2) * c23 + l1 * m3 * r2 * s3) * qd1
_MD23 = l1 * m3 * r2 * s3 * (2 * qd2 + qd3)
_put(
    "(70)",
    Mdot_minus_2C_11=sp.Integer(0),
    Mdot_minus_2C_22=sp.Integer(0),
    Mdot_minus_2C_33=sp.Integer(0),
    Mdot_minus_2C_12=_MD12,
    Mdot_minus_2C_21=-_MD12,
    Mdot_minus_2C_13=_MD13,
    Mdot_minus_2C_31=-_MD13,
    Mdot_minus_2C_23=_MD23,
    Mdot_minus_2C_32=-_MD23,
)
MISPRINTS["Mdot_minus_2C_12"] = (
    "prints '(m3 r2^2 + I3yy - I3zz)'; the correct bracket is "
    "'(m3 r2^2 + I3yy - I3xx)'; printed minus true = "
    "(I3xx - I3zz) sin(2 (q2 + q3)) qd1 (opposite sign for the 21/31 "
    "entries), nonzero unless I3xx = I3zz"
)
MISPRINTS["Mdot_minus_2C_21"] = MISPRINTS["Mdot_minus_2C_12"]
MISPRINTS["Mdot_minus_2C_13"] = MISPRINTS["Mdot_minus_2C_12"]
MISPRINTS["Mdot_minus_2C_31"] = MISPRINTS["Mdot_minus_2C_12"]
NOTES["Mdot_minus_2C_21"] = (
    "Not printed on its own: (70) prints 'Mdot12 - 2C12 = -(Mdot21 - 2C21) "
    "= <value>', so the 21 entry is minus the printed value; likewise 31 "
    "and 32."
)
NOTES["Mdot_minus_2C_12"] = (
    "The text reads 'I_{3zz}' (not I_{3xx}) in both the 12 and the 13 entry; "
    "transcribed literally."
)

# --------------------------------------------------------------------------
# Table 1 (not a PRINTED entry, but the source of the model)
# --------------------------------------------------------------------------
NOTES["Table 1"] = (
    "The DH table in the text file lacks several entries: for joint 1 only "
    "theta_1 = q1 and alpha_1 = -pi/2 are printed (d_1, a_1 blank), and for "
    "joint 2 alpha_2 is blank.  They are read from Figure 2 and eq. (56): "
    "d_1 = l0, a_1 = 0, alpha_2 = 0 (as in krondyn/robots/paper-3link.yaml)."
)

del M
