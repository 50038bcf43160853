"""Standalone source for M, C, g and τ in C, Python, Octave or Julia.

The exported code needs nothing from krondyn: C99 with ``<math.h>``
(``cc -std=c99 -Wall -Wextra -Werror -c`` compiles it), Python with
:mod:`math`, Octave / MATLAB function files, a Julia module. Every file starts
with a header giving the robot, the sha256 of its description, the argument
order and units, and the layout of the results.

The kernels are the ones the compiled models use
(:mod:`krondyn.codegen.spatial`, one state at a time).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Literal

from ..errors import KrondynError, OptionError
from ..robot import JointType, Robot
from .escape import c_text, identifier, julia_text, octave_text, python_text
from .printers import C, JULIA, OCTAVE, PYTHON_SCALAR, to_source
from .program import Program, upper_index
from ..version import __version__

__all__ = ["export", "LANGUAGES", "reserved_name", "export_identifier"]

LANGUAGES = ("c", "python", "octave", "julia", "jax", "casadi")
#: the escaping function of each language (:mod:`krondyn.codegen.escape`)
_ESCAPE = {"c": c_text, "python": python_text, "octave": octave_text, "julia": julia_text,
           "jax": python_text, "casadi": python_text}
Language = Literal["c", "python", "octave", "julia", "jax", "casadi"]


#: the generator's own names: the C and Octave exports call their kernels ``kd_kin``, ``kd_M``, …,
#: so an export named ``kd`` would define ``kd_M`` twice
_GENERATOR_PREFIXES = {"c": ("kd",), "octave": ("kd",)}
#: the C standard library's headers (C99–C17): ``math.h`` next to a program built with ``-I.``
#: would replace ``<math.h>``
_C_HEADERS = frozenset("""assert complex ctype errno fenv float inttypes iso646 limits locale math setjmp
    signal stdalign stdarg stdatomic stdbool stddef stdint stdio stdlib stdnoreturn string tgmath threads
    time uchar wchar wctype""".split())
#: besides the standard library, the modules the Python-language exports import (or might sit next to)
_PY_MODULES = frozenset({"numpy", "scipy", "jax", "jaxlib", "casadi", "sympy", "symengine", "krondyn"})


def _python_reserved(name: str) -> str | None:
    import keyword
    import sys
    if keyword.iskeyword(name) or keyword.issoftkeyword(name):
        return "a Python keyword (the module could not be imported by name)"
    stdlib = getattr(sys, "stdlib_module_names", frozenset())
    if name in stdlib or name in sys.builtin_module_names:
        return "a module of Python's standard library (the file would shadow it)"
    if name in _PY_MODULES:
        return f"the module {name} (the file would shadow it)"
    return None


def reserved_name(ident: str, lang: str) -> str | None:
    """Why *ident* cannot name a *lang* export, or None if it can.

    Reserved: the generator's own prefix ``kd`` (C, Octave), the C standard headers'
    names (C: ``math`` would write ``math.h``), Python's keywords, the standard library's
    module names and the modules the exports import (Python: ``math`` would write
    ``math.py``). The JAX and CasADi files are ``<ident>_jax.py`` / ``<ident>_casadi.py`` and
    the Julia module ``<Ident>Dynamics``: those names cannot be a standard module's.
    """
    if ident in _GENERATOR_PREFIXES.get(lang, ()):
        return f"the generated code's own {ident}_* functions use it"
    if lang == "c" and ident in _C_HEADERS:
        return f"{ident}.h is a C standard header"
    if lang == "python":
        return _python_reserved(ident)
    if lang in ("jax", "casadi"):
        return _python_reserved(f"{ident}_{lang}")
    return None


def export_identifier(robot_name: str, lang: str, name: str | None = None) -> str:
    """The identifier of an export (file and function prefix).

    An explicit *name* (``--name``) that is reserved for *lang* (:func:`reserved_name`) is an
    error; a robot name that is reserved is renamed by appending ``_robot`` (``math`` →
    ``math_robot.py``, ``kd`` → ``kd_robot.c``).

    >>> export_identifier("math", "python"), export_identifier("math", "julia")
    ('math_robot', 'math')
    """
    if name is not None:
        ident = identifier(name)
        why = reserved_name(ident, lang)
        if why:
            raise KrondynError(f"--name: {ident!r} is reserved for the {lang} export ({why}); choose another name")
        return ident
    ident = identifier(robot_name)
    if reserved_name(ident, lang):
        ident = identifier(ident[:40] + "_robot")
    return ident


def _units(robot: Robot) -> list[str]:
    kinds = ["revolute" if link.joint is JointType.REVOLUTE else "prismatic" for link in robot.links]
    out = []
    for i, k in enumerate(kinds, 1):
        u = "rad, rad/s, rad/s^2; torque N m" if k == "revolute" else "m, m/s, m/s^2; force N"
        m = robot.links[i - 1].mimic
        if m is None:
            out.append(f"q{robot.coordinate_of[i - 1] + 1}: {k} ({u})")
        else:                # a mimic joint: no coordinate of its own
            out.append(f"joint {i}: {k}, a mimic joint: {float(m.multiplier)!r} q{robot.coordinate_of[i - 1] + 1}"
                       f" + {float(m.offset)!r}, its torque mapped onto q{robot.coordinate_of[i - 1] + 1}")
    return out


def _header_lines(robot: Robot, prepared, version: str, lang: str, has_friction: bool) -> list[str]:
    """The header comment's lines; text from the robot's description (name, source,
    parameter names) only through the language's escaping function."""
    esc = _ESCAPE[lang]
    n = robot.nv
    lines = [
        f"krondyn {esc(version)}: closed-form dynamics of \"{esc(robot.name)}\" "
        + (f"(a floating base, {robot.n} joints: nv = {n})" if robot.floating else f"(n = {n})")
        + ", generated; do not edit.",
        f"Robot description sha256: {prepared.robot_hash}",
        f"Source: {esc(robot.source)}",
        "",
        "tau = M(q) qdd + C(q, qd) qd + g(q)" + (" + friction(qd)" if has_friction else ""),
        "  M: inertia matrix (Le, Nguyen & Nguyen 2020, eq. 28), symmetric, incl. rotor inertia G^2 Jm",
        "  C: Coriolis/centrifugal matrix by the Kronecker formula (eq. 52), Mdot - 2C skew-symmetric",
        "  g: gravity vector (eq. 45)",
    ]
    if has_friction:
        lines += ["  friction: G^2 B qd + |G| Tc+ (qd > 0) or |G| Tc- (qd < 0), 0 at rest,",
                  "    + phi1/2 (tanh(phi2 (qd + phi3)/2) - tanh(phi2 phi3/2)), the sigmoid friction",
                  "    phi1/(1 + exp(-phi2 (qd + phi3))) - phi1/(1 + exp(-phi2 phi3)) in a form that cannot overflow"]
    if robot.floating:
        nq, nv = robot.nq, robot.nv
        lines += ["", f"A floating base (Pinocchio's free-flyer): q has {nq} entries, [x, y, z (the base's position",
                  "  in the world, m; M, C, g, tau do not depend on it), qx, qy, qz, qw (the base's orientation,",
                  "  a unit quaternion: not checked here, normalise it), q1 .. q" + f"{robot.n}];",
                  f"  qd, qdd and tau have {nv}: [vx, vy, vz, wx, wy, wz (the base's linear and angular",
                  "  velocity, both in the base frame) or their rates, or the wrench on the base in the base",
                  f"  frame (force N, torque N m)] + the joints'; M, C are {nv} x {nv}. Gravity is given in the world",
                  "  frame; M depends on the joint angles only, g on the orientation (docs/conventions.md)."]
    lines += ["", "Joint order and units (SI):"] + ["  " + u for u in _units(robot)]
    if prepared.free:
        lines += ["", f"p: runtime parameters, {len(prepared.free)} values in this order:",
                  "  " + ", ".join(esc(p) for p in prepared.free)]
        lines += ["  (inertial: mass kg, centre of mass m in the link frame, inertia kg m^2 about the"
                  " centre of mass)"] if any(n_.startswith(("m", "c", "I")) for n_ in prepared.free) else []
    lines.append("")
    if lang == "c":
        lines += [f"Arrays are row-major: M[i*{n} + j] = M_ij (0-based).", "Functions:"]
    elif lang in ("jax", "casadi"):
        lines += ["0-based indices; M[i, j] = M_ij.", "Functions:"]
    elif lang == "python":
        lines += ["Functions take sequences of floats and return lists (M as a list of rows).", "Functions:"]
    else:
        lines += ["Indices are 1-based; M(i, j) = M_ij.", "Functions:"]
    return lines


def export(robot: Robot, lang: Language, output: str | os.PathLike, *, free=None, name: str | None = None,
           quiet: bool = False) -> list[Path]:
    """Write standalone source for M, C, g and τ of *robot*.

    Parameters
    ----------
    robot : Robot
    lang : {"c", "python", "octave", "julia"}
    output : path-like
        Directory to write to (created if needed).
    free : None, "inertial" or sequence of str
        Runtime parameters, as in :func:`krondyn.compile`; they become an
        argument ``p`` (after the states) of every function.
    name : str, optional
        Prefix of the functions and files (default: the robot's name, as an identifier).
        A name reserved for *lang* (:func:`reserved_name`: ``kd`` in C and Octave, a C
        standard header, a Python keyword or standard module) is an error; a robot name
        that is reserved gets ``_robot`` appended.

    Returns
    -------
    list of Path
        The files written.

    Examples
    --------
    ``krondyn export panda --lang c --output build/`` writes ``panda.h`` and
    ``panda.c`` with ``void panda_M(const double *q, double *M)`` etc.
    """
    from ..progress import Progress
    from .prepare import prepare
    from .mimic import mimic_programs
    from .spatial import spatial_programs

    if lang not in LANGUAGES:
        raise OptionError(f"--lang: expected one of {', '.join(LANGUAGES)}, got {lang!r}")
    if robot.floating:
        _check_floating_export(robot, lang)
    ident = export_identifier(robot.name, lang, name)
    out = Path(output)
    with Progress(quiet=quiet) as progress:
        progress.stage("preparing")
        prepared = prepare(robot, free, options="export")
        progress.stage("generating code")
        # mimic joints: the full robot's programs, projected onto the coordinates (codegen/mimic.py)
        # a floating base: kernels of q = [p, quaternion, joints] itself (spatial.base_gravity)
        programs = mimic_programs(prepared.robot, lambda r: spatial_programs(r, prepared.free,
                                                                             quaternion=r.floating))
        has_friction = any(link.actuator is not None for link in robot.links)
        header = _header_lines(robot, prepared, __version__, lang, has_friction)
        writer = {"c": _c, "python": _python, "octave": _octave, "julia": _julia}.get(lang) \
            or _module_writer(lang, prepared, __version__)
        files = writer(programs, robot.nv, len(prepared.free), ident, header, has_friction)
        written = _write_files(out, files)
    return written


def _check_floating_export(robot: Robot, lang: str) -> None:
    """What the export of a floating base does not take: mimic joints."""
    from ..errors import FloatingBaseError
    if robot.has_mimic:
        raise FloatingBaseError(f"{robot.source}: base: floating bases with mimic joints: krondyn export is not "
                                "there yet (load the robot with mimic=False)")


def _write_files(out: Path, files: dict[str, str]) -> list[Path]:
    """Write each file atomically (:func:`krondyn.io.files.write_atomic`) into *out*.

    An OS error (a file where the folder should be, no permission, a full
    disk) becomes a one-line :class:`KrondynError` naming the path.
    """
    from ..io.files import output_directory, write_atomic

    output_directory(out)
    written = []
    for fname, text in files.items():
        path = out / fname
        try:
            write_atomic(path, text)
        except IsADirectoryError:
            raise KrondynError(f"--output: cannot write {path}: a directory is in the way") from None
        except OSError as exc:
            raise KrondynError(f"--output: cannot write {path}: {exc.strerror or exc}") from None
        written.append(path)
    return written


def _module_writer(lang, prepared, version):
    """The JAX / CasADi writers (a Python module each, in their backend modules)."""
    from .casadi_backend import export_files as casadi_files
    from .jax_backend import export_files as jax_files
    write = {"jax": jax_files, "casadi": casadi_files}[lang]
    return lambda programs, n, m, ident, header, fr: write(programs, n, m, ident, header, fr,
                                                           prepared=prepared, version=version)


# --------------------------------------------------------------------------- C

def _c_kernel(prog: Program, fname: str, args) -> str:
    from .emit import scalar_kernel
    return scalar_kernel(prog, fname, tuple(args), "c", head="static ")


def _c(programs, n, m, ident, header, has_friction):
    nk = max(dict(programs["kin"].groups)["k"], 1)
    nu = n * (n + 1) // 2
    P = ", const double *p" if m else ""
    Pa = "p" if m else "0"
    protos = [
        (f"void {ident}_M(const double *q{P}, double *M)", f"M: {n}x{n}, row-major"),
        (f"void {ident}_C(const double *q, const double *qd{P}, double *C)", f"C: {n}x{n}, row-major"),
        (f"void {ident}_g(const double *q{P}, double *g)", f"g: {n}"),
        (f"void {ident}_tau(const double *q, const double *qd, const double *qdd{P}, double *tau)",
         f"tau: {n}" + (" (includes friction)" if has_friction else "")),
    ]
    guard = f"KRONDYN_{ident.upper()}_H"
    build = [f"Build: cc -std=c99 -O2 -c {ident}.c; link the program with -lm (the kernels call sin, cos",
             "and sqrt from the C math library), e.g. cc main.c " + f"{ident}.o -lm."]
    doc = header + [f"  {p};  -- {d}" for p, d in protos] + ["", *build]
    h = ["/*"] + [(" * " + ln).rstrip() for ln in doc] + [" */", f"#ifndef {guard}", f"#define {guard}", "",
                                                          f"#define {ident.upper()}_N {n}",
                                                          f"#define {ident.upper()}_NP {m}", ""]
    h += [f"{p};" for p, _ in protos]
    h += ["", f"#endif /* {guard} */", ""]
    c = ["/*"] + [(" * " + ln).rstrip() for ln in header[:3] + build] + [" */", f'#include "{ident}.h"',
                                                                  "#include <math.h>", ""]
    for k in ("kin", "g", "M", "C", "tau") + (("friction",) if has_friction else ()):
        args = {"kin": ("q", "p"), "g": ("q", "p"), "M": ("k", "p"), "C": ("k", "qd", "p"),
                "tau": ("k", "qd", "qdd", "p"), "friction": ("p",)}[k]
        c.append(_c_kernel(programs[k], f"kd_{k}", args))
        c.append("")
    c += [
        f"{protos[0][0]}",
        "{",
        f"    double k[{nk}], mu[{nu}];",
        "    int u = 0;",
        f"    kd_kin(q, {Pa}, k);",
        f"    kd_M(k, {Pa}, mu);",
        f"    for (int i = 0; i < {n}; i++)",
        f"        for (int j = i; j < {n}; j++, u++) {{ M[i * {n} + j] = mu[u]; M[j * {n} + i] = mu[u]; }}",
        "}", "",
        f"{protos[1][0]}",
        "{",
        f"    double k[{nk}];",
        f"    kd_kin(q, {Pa}, k);",
        f"    kd_C(k, qd, {Pa}, C);",
        "}", "",
        f"{protos[2][0]}",
        "{",
        f"    kd_g(q, {Pa}, g);",
        "}", "",
        f"{protos[3][0]}",
        "{",
        f"    double k[{nk}];",
        f"    kd_kin(q, {Pa}, k);",
        f"    kd_tau(k, qd, qdd, {Pa}, tau);",
    ]
    if has_friction:
        c += [
            f"    double fr[{6 * n}];",
            f"    kd_friction({Pa}, fr);",
            f"    for (int i = 0; i < {n}; i++)",
            f"        tau[i] += fr[i] * qd[i] + (qd[i] > 0 ? fr[{n} + i] : (qd[i] < 0 ? fr[{2 * n} + i] : 0.0))",
            f"                  + 0.5 * fr[{3 * n} + i] * (tanh(0.5 * fr[{4 * n} + i] * (qd[i] + fr[{5 * n} + i]))",
            f"                                           - tanh(0.5 * fr[{4 * n} + i] * fr[{5 * n} + i]));",
        ]
    c += ["}", ""]
    return {f"{ident}.h": "\n".join(h), f"{ident}.c": "\n".join(c)}


# --------------------------------------------------------------------------- Python

def _py_kernel(prog: Program, fname: str, args) -> str:
    from .emit import scalar_kernel
    return scalar_kernel(prog, fname, tuple(args), "python")


def _python(programs, n, m, ident, header, has_friction):
    P = ", p" if m else ""
    Pa = "p" if m else "()"
    sigs = [f"M(q{P}) -> {n} lists of {n}", f"C(q, qd{P}) -> {n} lists of {n}", f"g(q{P}) -> list of {n}",
            f"tau(q, qd, qdd{P}) -> list of {n}"]
    doc = header + ["  " + s for s in sigs]
    lines = ['"""' + doc[0]] + doc[1:] + ['"""',
             "from math import sin as _sin, cos as _cos, tan as _tan, sqrt as _sqrt, exp as _exp, log as _log, tanh as _tanh",
             "", f"N = {n}", f"NP = {m}", "", ""]
    for k, args in (("kin", ("q", "p")), ("g", ("q", "p")), ("M", ("k", "p")), ("C", ("k", "qd", "p")),
                    ("tau", ("k", "qd", "qdd", "p")), ("friction", ("p",))):
        lines.append(_py_kernel(programs[k], f"_{k}", args))
        lines += ["", ""]
    up = upper_index(n)
    lines += [
        f"def M(q{P}):",
        f'    """Inertia matrix (eq. 28) as {n} rows."""',
        f"    mu = _M(_kin(q, {Pa}), {Pa})",
        f"    out = [[0.0] * {n} for _ in range({n})]",
        f"    for u, (i, j) in enumerate({up!r}):",
        "        out[i][j] = out[j][i] = mu[u]",
        "    return out", "", "",
        f"def C(q, qd{P}):",
        f'    """Coriolis/centrifugal matrix (eq. 52) as {n} rows."""',
        f"    c = _C(_kin(q, {Pa}), qd, {Pa})",
        f"    return [c[i * {n}:(i + 1) * {n}] for i in range({n})]", "", "",
        f"def g(q{P}):",
        '    """Gravity vector (eq. 45)."""',
        f"    return _g(q, {Pa})", "", "",
        f"def tau(q, qd, qdd{P}):",
        '    """Inverse dynamics M qdd + C qd + g' + (' + friction."""' if has_friction else '."""'),
        f"    t = _tau(_kin(q, {Pa}), qd, qdd, {Pa})",
    ]
    if has_friction:
        lines += [
            f"    fr = _friction({Pa})",
            f"    for i in range({n}):",
            f"        c = fr[{n} + i] if qd[i] > 0 else (fr[{2 * n} + i] if qd[i] < 0 else 0.0)",
            f"        a, o = 0.5 * fr[{4 * n} + i], fr[{5 * n} + i]",
            f"        t[i] += fr[i] * qd[i] + c + 0.5 * fr[{3 * n} + i] * (_tanh(a * (qd[i] + o)) - _tanh(a * o))",
        ]
    lines += ["    return t", ""]
    return {f"{ident}.py": "\n".join(lines)}


# --------------------------------------------------------------------------- Octave and Julia

def _ml_body(prog: Program, lang, index, indent="  ", end=";"):
    syms = prog.symbols

    def sym(s):
        arr, i = syms[s]
        return f"t{i}" if arr == "t" else index(arr, i)
    lines = [f"{indent}{sym(s)} = {to_source(e, lang, sym)}{end}" for s, e in prog.temps]
    outs = [to_source(e, lang, sym) for e in prog.outputs]
    return lines, outs


def _octave(programs, n, m, ident, header, has_friction):
    P = ", p" if m else ""

    def idx(arr, i):
        return f"{arr}({i + 1})"
    files = {}
    comment = ["% " + ln if ln else "%" for ln in header]

    def local(kernel, args):
        lines, outs = _ml_body(programs[kernel], OCTAVE, idx)
        size = len(outs)
        body = [f"function out = kd_{kernel}({', '.join(args)})"] + lines
        body.append(f"  out = zeros({size}, 1);")
        body += [f"  out({j + 1}) = {o};" for j, o in enumerate(outs)]
        body.append("end")
        return body

    def file(fname, sig, doc, body, locals_):
        text = [f"function {sig}"] + ["  " + ln for ln in comment] + [f"  % {doc}"] + body + ["end", ""]
        for lk in locals_:
            text += lk + [""]
        files[f"{fname}.m"] = "\n".join(text)

    pa = "p" if m else "[]"
    up = upper_index(n)
    mbody = [f"  mu = kd_M(kd_kin(q, {pa}), {pa});", f"  M = zeros({n}, {n});"]
    for u, (i, j) in enumerate(up):
        mbody.append(f"  M({i + 1}, {j + 1}) = mu({u + 1});" + (f" M({j + 1}, {i + 1}) = mu({u + 1});" if i != j else ""))
    file(f"{ident}_M", f"M = {ident}_M(q{P})", f"M = {ident}_M(q{P}): {n}x{n} inertia matrix (eq. 28)", mbody,
         [local("kin", ("q", "p")), local("M", ("k", "p"))])
    file(f"{ident}_C", f"C = {ident}_C(q, qd{P})", f"C = {ident}_C(q, qd{P}): {n}x{n} Coriolis matrix (eq. 52)",
         [f"  c = kd_C(kd_kin(q, {pa}), qd, {pa});", f"  C = reshape(c, {n}, {n}).';"],
         [local("kin", ("q", "p")), local("C", ("k", "qd", "p"))])
    file(f"{ident}_g", f"g = {ident}_g(q{P})", f"g = {ident}_g(q{P}): gravity vector (eq. 45), {n}x1",
         [f"  g = kd_g(q, {pa});"], [local("g", ("q", "p"))])
    tbody = [f"  tau = kd_tau(kd_kin(q, {pa}), qd, qdd, {pa});"]
    locs = [local("kin", ("q", "p")), local("tau", ("k", "qd", "qdd", "p"))]
    if has_friction:
        tbody += [f"  fr = kd_friction({pa});", "  qd = qd(:);",
                  f"  coul = fr({n + 1}:{2 * n}) .* (qd > 0) + fr({2 * n + 1}:{3 * n}) .* (qd < 0);",
                  f"  a = 0.5 * fr({4 * n + 1}:{5 * n}); o = fr({5 * n + 1}:{6 * n});",
                  f"  sig = 0.5 * fr({3 * n + 1}:{4 * n}) .* (tanh(a .* (qd + o)) - tanh(a .* o));",
                  f"  tau = tau + fr(1:{n}) .* qd + coul + sig;"]
        locs.append(local("friction", ("p",)))
    file(f"{ident}_tau", f"tau = {ident}_tau(q, qd, qdd{P})",
         f"tau = {ident}_tau(q, qd, qdd{P}): inverse dynamics, {n}x1", tbody, locs)
    return files


def _julia(programs, n, m, ident, header, has_friction):
    P = ", p" if m else ""
    pa = "p" if m else "Float64[]"

    def idx(arr, i):
        return f"{arr}[{i + 1}]"
    modname = "".join(part.capitalize() for part in ident.split("_")) + "Dynamics"
    lines = ['"""'] + header + \
        [f"  {ident}_M(q{P}), {ident}_C(q, qd{P}), {ident}_g(q{P}), {ident}_tau(q, qd, qdd{P})", '"""',
         f"module {modname}", "", f"export {ident}_M, {ident}_C, {ident}_g, {ident}_tau", ""]

    def kern(kernel, args):
        body, outs = _ml_body(programs[kernel], JULIA, idx, indent="    ", end="")
        out = [f"function _kd_{kernel}({', '.join(args)})"] + body
        out.append(f"    return Float64[{', '.join(outs)}]" if outs else "    return Float64[]")
        out.append("end")
        return out

    for k, args in (("kin", ("q", "p")), ("g", ("q", "p")), ("M", ("k", "p")), ("C", ("k", "qd", "p")),
                    ("tau", ("k", "qd", "qdd", "p")), ("friction", ("p",))):
        lines += kern(k, args) + [""]
    up = upper_index(n)
    lines += [f'"""{ident}_M(q{P}): {n}×{n} inertia matrix (eq. 28)."""',
              f"function {ident}_M(q{P})", f"    mu = _kd_M(_kd_kin(q, {pa}), {pa})",
              f"    M = zeros({n}, {n})"]
    for u, (i, j) in enumerate(up):
        lines.append(f"    M[{i + 1}, {j + 1}] = mu[{u + 1}]" + (f"; M[{j + 1}, {i + 1}] = mu[{u + 1}]" if i != j else ""))
    lines += ["    return M", "end", "",
              f'"""{ident}_C(q, qd{P}): {n}×{n} Coriolis matrix (eq. 52)."""',
              f"function {ident}_C(q, qd{P})", f"    c = _kd_C(_kd_kin(q, {pa}), qd, {pa})",
              f"    return permutedims(reshape(c, {n}, {n}))", "end", "",
              f'"""{ident}_g(q{P}): gravity vector (eq. 45)."""',
              f"function {ident}_g(q{P})", f"    return _kd_g(q, {pa})", "end", "",
              f'"""{ident}_tau(q, qd, qdd{P}): inverse dynamics."""',
              f"function {ident}_tau(q, qd, qdd{P})", f"    t = _kd_tau(_kd_kin(q, {pa}), qd, qdd, {pa})"]
    if has_friction:
        lines += [f"    fr = _kd_friction({pa})", f"    for i in 1:{n}",
                  f"        c = qd[i] > 0 ? fr[{n} + i] : (qd[i] < 0 ? fr[{2 * n} + i] : 0.0)",
                  f"        a, o = 0.5 * fr[{4 * n} + i], fr[{5 * n} + i]",
                  f"        t[i] += fr[i] * qd[i] + c + 0.5 * fr[{3 * n} + i] * (tanh(a * (qd[i] + o)) - tanh(a * o))",
                  "    end"]
    lines += ["    return t", "end", "", "end # module", ""]
    return {f"{ident}.jl": "\n".join(lines)}
