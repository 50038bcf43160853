"""The compiled backend: a CPython extension module in C, built with the
machine's C compiler and loaded in-process.

Layout of the generated sources (compiled in parallel, one compiler process
per translation unit, linked into one shared object):

``kd.h``
    sizes and the kernel prototypes;
``kd_kernels_<i>.c``
    the kernels, packed into units of about equal size: ``kd_<kernel>(…)``
    for one state at a time, straight-line code printed from the
    :class:`~krondyn.codegen.program.Program` of each kernel, and
    ``kv_<kernel>(…)``, the same programs over GCC/Clang vector types
    (``KD_W`` states per call, one per lane: 8 with AVX-512, 4 with AVX,
    else 2), used for batches;
``kd_large_<i>.c``, ``kd_lean_<i>.c``, ``kd_cut_<i>.c``
    kernels of over :data:`~krondyn.codegen.c_split.SPLIT_ABOVE` statements (chains of
    ~25 joints and more), cut into parts of a few hundred statements
    (:mod:`krondyn.codegen.c_split`), in units of their own, of about :data:`UNIT_COST`
    each, built with the flags of :data:`UNIT_FLAGS`: the compile time then grows
    about linearly with the code; past :data:`~krondyn.codegen.c_split.VECTOR_ABOVE`
    statements (~25 joints) the model has no vector kernels (``KD_NO_VECTOR``);
``kd_module.c``
    the packaged glue ``templates/common.c`` + ``module.c`` (or ``extra.c``)
    + ``tail.c``: the Python type ``Kernel`` (its runtime parameters, friction
    constants) with METH_FASTCALL methods ``M, C, g, MCg, tau, qdd, Mdot,
    dM_dq, friction`` (the extra module, built on first use: ``fk, jacobian,
    jacobian_dot_qd, tau_derivatives, qdd_derivatives``); each takes one
    state, shape (n,), or a batch, shape (N, n) (any array-like; float64
    C-contiguous arrays are read in place), checks shapes and finiteness, and
    runs the batch loop in C with the GIL released, split over threads by the
    batch driver (``templates/batch.c``).

Flags: ``-O2 -ffp-contract=off`` (no fused multiply-adds, so a batch gives
the same bits as a loop over single states) and ``-march=native
-mprefer-vector-width=256`` where the compiler accepts it (the cache key includes the CPU;
the vector width: :meth:`Compiler.flags`); -O1 for the glue and -O1
with the SLP vectoriser for the parts of cut kernels (:data:`UNIT_FLAGS`). The
units are compiled as :func:`iter_sources` prints them, one compiler per processor.
"""
from __future__ import annotations

import hashlib
import os
import platform
import re
import shutil
import subprocess
import sys
import sysconfig
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import symengine as se

from ..errors import CompileError, KrondynError
from .emit import scalar_kernel
from .limits import MAX_JOINTS, MAX_SOURCE_BYTES, check_joint_count, check_source_size
from .program import KERNEL_ARGS, PART_KERNELS, PART_VECTOR, kernel_args, used_symbols, vector_symbols
from .printers import C, C_VECTOR, to_source
from .program import Program

__all__ = ["Compiler", "find_compiler", "generate_sources", "iter_sources", "build_extension", "CompileError",
           "KERNEL_ARGS", "COMPILE_TIMEOUT", "MAX_SOURCE_BYTES", "check_source_size", "MAX_JOINTS",
           "check_joint_count"]

#: seconds one compiler process may run (each translation unit, and the link) before it is
#: stopped and the build fails (the NumPy backend is used instead, with a CompilerWarning)
COMPILE_TIMEOUT = 600.0




@dataclass(frozen=True)
class Compiler:
    """A C compiler found on this machine."""
    path: str
    identity: str         # for the cache key: path, size, mtime, CPU

    @property
    def native(self) -> bool:
        """Whether it accepts ``-march=native`` (asked once per process, at build time)."""
        return _accepts_native(self.path)

    def flags(self) -> list[str]:
        out = ["-O2", "-fPIC", "-ffp-contract=off", "-fno-math-errno", "-fvisibility=hidden",
               "-Wno-psabi"]
        if self.native:
            # 256-bit vectors at most: GCC 12's SLP vectoriser with 512-bit AVX-512 vectors
            # miscompiles cut kernels (the stores of a part that copies scratch values between
            # runs of zeros: Tiago's M, 3 entries 0.3 off, reproduced outside krondyn at -O1
            # -ftree-slp-vectorize and -O2 with -march=x86-64-v4; right with this flag, with
            # -fno-tree-slp-vectorize or without AVX-512). Vectorising straight-line code
            # wider gains nothing measurable here.
            out += ["-march=native", "-mprefer-vector-width=256"]
        return out


def _cpu_identity() -> str:
    text = platform.machine()     # (platform.processor() would start a process)
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            info = fh.read(65536)
        lines = [ln for ln in info.splitlines() if ln.split(":")[0].strip() in ("model name", "flags", "Features")]
        text += "\n" + "\n".join(sorted(set(lines)))
    except OSError:
        pass
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@lru_cache(maxsize=None)
def _accepts_native(path: str) -> bool:
    try:
        res = subprocess.run([path, "-march=native", "-mprefer-vector-width=256", "-E", "-x", "c", os.devnull],
                             capture_output=True,
                             timeout=min(30.0, COMPILE_TIMEOUT), stdin=subprocess.DEVNULL)
    except (OSError, subprocess.SubprocessError):
        return False
    return res.returncode == 0


@lru_cache(maxsize=None)
def _probe(path: str) -> Compiler | None:
    """The compiler at *path* (no process is started: the cache key needs only
    the file's identity, so that a warm load stays fast)."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    if not os.access(path, os.X_OK):
        return None
    return Compiler(path, f"{path}:{st.st_size}:{st.st_mtime_ns}:{_cpu_identity()}")


def find_compiler() -> Compiler | None:
    """The machine's C compiler: ``$CC``, the compiler Python was built with,
    then ``cc``, ``gcc``, ``clang`` on the PATH; None if there is none."""
    candidates = []
    env = os.environ.get("CC")
    if env:
        candidates.append(env.split()[0])
    cfg = sysconfig.get_config_var("CC")
    if cfg:
        candidates.append(cfg.split()[0])
    candidates += ["cc", "gcc", "clang"]
    for name in candidates:
        path = shutil.which(name)
        if path:
            comp = _probe(os.path.realpath(path))
            if comp is not None:
                return comp
    return None


def compiler_key(comp: Compiler | None) -> str:
    """What of the compiler and Python ABI goes into the cache key."""
    import numpy
    abi = f"{sys.implementation.cache_tag} {sysconfig.get_config_var('EXT_SUFFIX')} numpy {numpy.__version__}"
    return f"{abi} | {comp.identity if comp else 'none'}"


# --------------------------------------------------------------------------- printing kernels

def _spell(prog: Program, vector: bool):
    syms = prog.symbols

    def sym(s):
        arr, i = syms[s]
        return f"t{i}" if arr == "t" else f"{arr}[{i}]"
    return sym


def emit_kernel(prog: Program, name: str, *, vector: bool, static: bool = False) -> str:
    """The C function of one kernel: scalar ``double`` (:func:`krondyn.codegen.emit.scalar_kernel`,
    shared with ``export``) or vector ``kd_v``."""
    args = kernel_args(prog)
    head = "static " if static else "KD_HIDDEN "
    if not vector:
        return scalar_kernel(prog, name, args, "c", head=head)
    sym = _spell(prog, vector)
    params = [f"const double *restrict {a}" if a == "p" else f"const kd_v *restrict {a}" for a in args]
    params.append("kd_v *restrict out")
    lines = [f"{head}void {name}({', '.join(params)})", "{"]
    used = used_symbols(prog)
    for a in args:
        if not any(prog.symbols.get(s, ("", 0))[0] == a for s in used):
            lines.append(f"    (void){a};")
    vsyms = vector_symbols(prog)

    def is_vec(e):
        return bool(e.free_symbols & vsyms)
    # sin/cos pairs of one argument: one kv_sincos call
    trig = {}
    for s, e in prog.temps:
        if isinstance(e, (se.sin, se.cos)) and is_vec(e):
            trig.setdefault(e.args[0], {})[type(e).__name__] = s
    done = set()
    for s, e in prog.temps:
        if s in done:
            continue
        if isinstance(e, (se.sin, se.cos)) and is_vec(e):
            pair = trig[e.args[0]]
            if "sin" in pair and "cos" in pair:
                ts, tc = sym(pair["sin"]), sym(pair["cos"])
                lines.append(f"    kd_v {ts}, {tc}; kv_sincos({to_source(e.args[0], C, sym)}, &{ts}, &{tc});")
                done.update(pair.values())
                continue
        if is_vec(e):
            src = to_source(e, C_VECTOR, sym, scalar_lang=C, is_vector=is_vec)
            lines.append(f"    const kd_v {sym(s)} = {src};")
        else:
            lines.append(f"    const double {sym(s)} = {to_source(e, C, sym)};")
    for j, e in enumerate(prog.outputs):
        if is_vec(e):
            src = to_source(e, C_VECTOR, sym, scalar_lang=C, is_vector=is_vec)
        else:
            src = f"kv_splat({to_source(e, C, sym)})"
        lines.append(f"    out[{j}] = {src};")
    lines.append("}")
    return "\n".join(lines)


_HEADER = r"""/* krondyn {version}: generated code for {robot} (n = {n}); do not edit. */
#ifndef KD_H
#define KD_H
#include <math.h>
#define KD_N {n}
#define KD_NP {m}
#define KD_NPA {m_alloc}
#define KD_NK {nk}
#define KD_NKA {nk_alloc}
#define KD_NU {nu}
{costs}
#if defined(__GNUC__)
#define KD_HIDDEN __attribute__((visibility("hidden")))
#define KD_NOINLINE __attribute__((noinline))
#else
#define KD_HIDDEN
#define KD_NOINLINE
#endif
#if defined(__GNUC__) && !defined(KD_NO_VECTOR)
#  if defined(__AVX512F__)
#    define KD_W 8
#  elif defined(__AVX__)
#    define KD_W 4
#  else
#    define KD_W 2
#  endif
typedef double kd_v __attribute__((vector_size(8 * KD_W)));
#else
#  define KD_W 1
#endif
{prototypes}
#endif
"""

_VECTOR_HELPERS = r"""
#define kv_splat(x) ((kd_v){0} + (x))
static inline void kv_sincos(kd_v x, kd_v *s, kd_v *c)
{
    kd_v a, b;
    for (int l = 0; l < KD_W; l++) { a[l] = sin(x[l]); b[l] = cos(x[l]); }
    *s = a; *c = b;
}
#define KV_MAP1(name, f) static inline kd_v name(kd_v x) { kd_v r; for (int l = 0; l < KD_W; l++) r[l] = f(x[l]); return r; }
KV_MAP1(kv_sin, sin)
KV_MAP1(kv_cos, cos)
KV_MAP1(kv_tan, tan)
KV_MAP1(kv_sqrt, sqrt)
KV_MAP1(kv_exp, exp)
KV_MAP1(kv_log, log)
KV_MAP1(kv_fabs, fabs)
static inline kd_v kv_pow(kd_v x, double y) { kd_v r; for (int l = 0; l < KD_W; l++) r[l] = pow(x[l], y); return r; }
"""


#: cost of one sin, cos, sqrt, … in units of one addition or multiplication (:func:`kernel_cost`):
#: fitted to the Panda's batches (g, 145 operations and 14 sines and cosines, 0.072 µs per
#: state; MCg, 2 549 and 14, 0.19 µs): 0.049 ns per operation, 4.6 ns per function
FUN_COST = 90


def kernel_cost(prog: Program) -> int:
    """Work of one state of kernel *prog*, in additions: its operations, a function call
    (sin, cos, sqrt, …) counted as FUN_COST. The batch driver starts a thread only for
    ``KD_MIN_WORK`` of it (templates/batch.c), so a cheap kernel such as g needs a larger
    batch than MCg before a second thread pays off.

    >>> kernel_cost(_doc_program())     # sin(q0)*2 + cos(q0)*3: 3 operations, 2 functions
    183
    """
    ops = prog.ops()
    return max(1, ops["total"] - ops["fun"] + FUN_COST * ops["fun"])


def _doc_program() -> Program:
    import symengine as se
    from .program import build_program
    q0 = se.Symbol("_q_0")
    return build_program("g", [("g", [se.sin(q0) * 2 + se.cos(q0) * 3])], {q0: ("q", 0)}, cse=False)


def _prototype(name: str, kernel: str, vector: bool) -> str:
    args = KERNEL_ARGS[kernel]
    T = "kd_v" if vector else "double"
    params = [f"const double *restrict {a}" if a == "p" or not vector else f"const kd_v *restrict {a}" for a in args]
    params.append(f"{T} *restrict out")
    return f"KD_HIDDEN void {name}({', '.join(params)});"


_TEMPLATES = {"main": "module.c", "extra": "extra.c"}


def _support_c(support, n: int) -> str:
    """The rows of ``support[KD_N + 1][KD_N]`` (extra.c): per frame, per joint, 1 where the joint
    moves the frame; empty *support*: a chain's (j < frame)."""
    if not support:
        support = [[j < min(f, n) for j in range(n)] for f in range(1, n + 2)]
    return ", ".join("{" + ", ".join("1" if x else "0" for x in row) + "}" for row in support) or "{0}"


def _frame_names_c(pairs) -> str:
    """The entries of ``frame_names[]`` (extra.c): {name, its UTF-8 size, frame number}, the name
    through the one C escaping function, then the end {NULL, 0, 0}."""
    rows = [f"{{{_c_string(name)}, {len(str(name).encode('utf-8', 'replace'))}, {int(number)}}}" for name, number in pairs]
    return ", ".join(rows + ["{NULL, 0, 0}"])


def generate_sources(programs: dict[str, Program], *, n: int, m: int, module: str, robot_name: str,
                     param_names: tuple[str, ...], version: str, part: str = "main",
                     docs: dict[str, str] | None = None, revolute: tuple[bool, ...] = (),
                     support=(), world_gravity=None, frame_names=()) -> dict[str, str]:
    """The C sources of the extension module ``module`` (file name → text).

    *part* is ``"main"`` (M, C, g, τ, q̈, Ṁ, ∂M/∂q, friction) or ``"extra"``
    (fk, Jacobians, derivatives; needs *revolute*, one flag per joint, and *support*, per frame
    the joints that move it — :func:`krondyn.codegen.taskspace.support_table`, empty for a
    chain's; and *frame_names*, the (name, frame number) pairs its link argument takes,
    :func:`krondyn.codegen.taskspace.frame_numbers`); *docs*
    gives the docstring of each method (``help()`` shows it). *world_gravity* (g_W, three
    numbers) marks a floating base's model: its methods also take q of nv + 1 entries
    (``templates/common.c``, ``get_configuration``).
    """
    return dict(iter_sources(programs, n=n, m=m, module=module, robot_name=robot_name, param_names=param_names,
                             version=version, part=part, docs=docs, revolute=revolute, support=support,
                             world_gravity=world_gravity, frame_names=frame_names))


def iter_sources(programs: dict[str, Program], *, n: int, m: int, module: str, robot_name: str,
                 param_names: tuple[str, ...], version: str, part: str = "main",
                 docs: dict[str, str] | None = None, revolute: tuple[bool, ...] = (), support=(),
                 world_gravity=None, frame_names=()):
    """The (file name, text) pairs of :func:`generate_sources`, ``kd.h`` first, each unit as soon
    as it is printed: :func:`build_extension` compiles the first units of a long chain while the
    others are printed (the printing of a 50-joint chain takes 0.6 s)."""
    kernels, vector = PART_KERNELS[part], PART_VECTOR[part]
    from .c_split import VECTOR_ABOVE
    split_above, also_above = _split_above()
    # the biggest kernel first (the Coriolis kernel): if it is cut and has no vector version,
    # so is the model, and its units can be compiled while the other kernels are printed
    # (it has at least one statement per temporary and output: decided before printing, so that
    # kd.h and the module glue are compiled while it prints)
    order = sorted(kernels, key=lambda k: -(len(programs[k].temps) + len(programs[k].outputs)))
    first = len(programs[order[0]].temps) + len(programs[order[0]].outputs)
    stream = first > VECTOR_ABOVE and first > split_above
    scalar = {} if stream else {k: emit_kernel(programs[k], f"kd_{k}", vector=False) for k in kernels}
    # A model with a kernel over VECTOR_ABOVE statements (chains of ~25 joints and more) gets
    # no vector kernels: they would double the compile time, for batches 1.7x faster at 30
    # joints (docs/benchmarks.md, "Scaling"); its batches run the scalar kernels, on threads.
    large = stream or any(_statements(t) > VECTOR_ABOVE for t in scalar.values())
    if large:
        vector = ()
    nk = dict(programs["kin"].groups)["k"]
    nu = n * (n + 1) // 2
    protos = [_prototype(f"kd_{k}", k, False) for k in kernels]
    protos.append("#if KD_W > 1")
    protos += [_prototype(f"kv_{k}", k, True) for k in vector]
    protos.append("#endif")
    costs = "\n".join(f"#define KD_COST_{k} {kernel_cost(programs[k])}" for k in kernels)
    header = _HEADER.format(version=version, robot=_c_comment(robot_name), n=n, m=m, m_alloc=max(m, 1),
                            nk=nk, nk_alloc=max(nk, 1), nu=nu, costs=costs, prototypes="\n".join(protos))
    if large:
        header = header.replace("#include <math.h>\n", "#include <math.h>\n#define KD_NO_VECTOR 1\n", 1)
    if world_gravity is not None:
        gx, gy, gz = (repr(float(x)) for x in world_gravity)
        header = header.replace("#include <math.h>\n", "#include <math.h>\n#define KD_FLOATING 1\n"
                                f"#define KD_NQ (KD_N + 1)\n#define KD_GX {gx}\n#define KD_GY {gy}\n"
                                f"#define KD_GZ {gz}\n", 1)
    yield "kd.h", header
    # the module glue first: it needs only kd.h (compiled while the kernels are printed)
    names = ", ".join(_c_string(s) for s in param_names) or "0"
    docs = docs or {}
    text = "\n".join(_template(t) for t in ("common.c", "batch.c", _TEMPLATES[part], "tail.c"))
    text = re.sub(r"@DOC:(\w+)@", lambda mo: _c_string(docs.get(mo.group(1), mo.group(1))), text)
    yield "kd_module.c", text.replace("@MODULE@", module).replace("@PARAM_NAMES@", names) \
        .replace("@ROBOT@", _c_string(robot_name)).replace("@VERSION@", version) \
        .replace("@REVOLUTE@", ", ".join("1" if r else "0" for r in revolute) or "0") \
        .replace("@SUPPORT@", _support_c(support, n)) \
        .replace("@NF@", str(len(support) if support else n + 1)) \
        .replace("@FRAME_NAMES@", _frame_names_c(frame_names))
    # Kernels packed into translation units of about equal size, so that the
    # compiler runs in parallel on a big robot and starts few processes on a small one;
    # kernels over SPLIT_ABOVE statements are cut into parts (c_split.py) that go into
    # units of their own: kd_large_<i>.c and kd_lean_<i>.c (at -O1 with SLP vectorisation, see
    # UNIT_FLAGS), kd_cut_<i>.c for other kernels and kd_vlarge_<i>.c for vector kernels (-O2;
    # the latter only where SPLIT_ABOVE < VECTOR_ABOVE).
    # A streamed model's cut kernels are packed one kernel at a time, as they are printed.
    cut_model = stream or any(_statements(t) > split_above for t in scalar.values())
    limit = min(split_above, also_above) if cut_model else split_above
    whole: list[str] = []
    cut: dict[str, list[str]] = {}
    count: dict[str, int] = {}

    def units(prefix, packed):
        for parts in packed:
            i = count[prefix] = count.get(prefix, -1) + 1
            body = ['#include "kd.h"', "#if KD_W > 1", _VECTOR_HELPERS, "#endif"] + parts
            yield f"{prefix}_{i}.c", "\n\n".join(body) + "\n"

    for k, vec in [(k, False) for k in (order if stream else kernels)] + [(k, True) for k in vector]:
        name = f"{'kv' if vec else 'kd'}_{k}"
        text = emit_kernel(programs[k], name, vector=True) if vec else \
            scalar.pop(k, None) or emit_kernel(programs[k], name, vector=False)
        pieces = [text] if _statements(text) <= limit else _cut(text, vec, k)
        if vec:
            pieces = ["#if KD_W > 1\n" + t + "\n#endif" for t in pieces]
        if len(pieces) == 1:
            whole += pieces
        elif stream:
            yield from units(_cut_prefix(k, vec), _pack_cost(pieces))
        else:
            cut.setdefault(_cut_prefix(k, vec), []).extend(pieces)
    for prefix, pieces in sorted(cut.items()):
        yield from units(prefix, _pack_cost(pieces))
    yield from units("kd_kernels", _pack(whole))


def _statements(text: str) -> int:
    return text.count("\n") - 2


def _split_above() -> tuple[int, int]:
    from . import c_split
    return c_split.SPLIT_ABOVE, c_split.ALSO_SPLIT_ABOVE


def _cut_prefix(kernel: str, vector: bool) -> str:
    if vector:
        return "kd_vlarge"
    return "kd_lean" if kernel in LEAN_KERNELS else "kd_large" if kernel in SLP_KERNELS else "kd_cut"


def _cut(text: str, vector: bool, kernel: str) -> list[str]:
    """One kernel's parts and driver (:func:`krondyn.codegen.c_split.split_function`)."""
    from .c_split import KERNEL_PART_STATEMENTS, PART_STATEMENTS, split_function
    return split_function(text, vector=vector, statements=KERNEL_PART_STATEMENTS.get(kernel, PART_STATEMENTS))


#: -O2 replaced by these flags in the units whose name starts with the key. The module glue
#: (argument checks, copies) needs no -O2 and compiles in half the time. The parts of cut
#: scalar kernels are built at -O1 with GCC's SLP vectoriser, the pass of -O2 that makes them
#: fast (plain -O1: M 2.4x and C 1.25x slower): the mass matrix in ``kd_large_<i>.c``, the
#: others (:data:`LEAN_KERNELS`) in ``kd_lean_<i>.c`` with four -O1 passes off (straight-line
#: strength reduction, dominator optimisations, dead-store elimination, constant propagation)
#: that M needs (1.4x slower without) but C, τ and the kinematics do not. Measured on a
#: 50-joint chain, one state, against -O2: C +1 to 4 % time (9.4 µs), τ 4 % faster, the
#: kinematics the same; compiler CPU time C -25 %, τ -40 %, the kinematics -20 %, M the same.
#: The -O2 passes tried off one by one (scheduling, PRE/GCSE, VRP, DSE, strength reduction, IRA
#: options, --param limits) change GCC's time on these parts by under 10 %.
UNIT_FLAGS = {"kd_module": ("-O1",), "kd_large_": ("-O1", "-ftree-slp-vectorize"),
              "kd_lean_": ("-O1", "-ftree-slp-vectorize", "-fno-tree-slsr", "-fno-tree-dominator-opts",
                           "-fno-tree-dse", "-fno-dse", "-fno-tree-ccp")}
#: the cut scalar kernels built in ``kd_lean_<i>.c`` units (:data:`UNIT_FLAGS`); the other cut
#: kernels measured at -O1 with SLP (M) go into ``kd_large_<i>.c``; the rest (g, and the
#: task-space and derivative kernels of the extra module) into ``kd_cut_<i>.c``, at -O2
LEAN_KERNELS = ("C", "tau", "kin")
SLP_KERNELS = ("M",)


def unit_flags(unit: str, flags: list[str]) -> list[str]:
    """The compiler *flags* for translation unit *unit* (-O2 replaced per :data:`UNIT_FLAGS`)."""
    for prefix, repl in UNIT_FLAGS.items():
        if unit.startswith(prefix):
            out = []
            for f in flags:
                out += list(repl) if f == "-O2" else [f]
            return out
    return list(flags)


def compile_cost(text: str) -> int:
    """An estimate of GCC's time on *text*: arithmetic operators plus 1.8 per line (fitted on the
    parts of the cut kernels of a 50-joint chain at -O2; about 7 000 per second of CPU time)."""
    return sum(text.count(c) for c in "+-*/") + (9 * text.count("\n")) // 5


#: estimated compile cost (:func:`compile_cost`) of one unit of cut kernel parts (~1.5 s of CPU)
UNIT_COST = 10000


def _pack_cost(pieces: list[str]) -> list[list[str]]:
    """Cut kernel parts packed into units of about :data:`UNIT_COST` each (biggest first), so that
    the compiler processes, taken longest first, finish together."""
    costs = {id(p): compile_cost(p) for p in pieces}
    units: list[list] = []
    for piece in sorted(pieces, key=lambda p: -costs[id(p)]):
        for unit in units:
            if unit[0] + costs[id(piece)] <= UNIT_COST:
                unit[0] += costs[id(piece)]
                unit[1].append(piece)
                break
        else:
            units.append([costs[id(piece)], [piece]])
    return [parts for _, parts in units]


def _pack(texts: list[str]) -> list[list[str]]:
    """*texts* packed into a few lists of about equal total size (biggest first)."""
    total = sum(len(t) for t in texts)
    limit = max(40000, total // 6)
    units: list[list] = []
    for text in sorted(texts, key=len, reverse=True):
        for unit in units:
            if unit[0] + len(text) <= limit:
                unit[0] += len(text)
                unit[1].append(text)
                break
        else:
            units.append([len(text), [text]])
    return [parts for _, parts in units]


def _c_string(s: str) -> str:
    from .escape import c_string
    return c_string(s)


def _c_comment(s: str) -> str:
    from .escape import c_text
    return c_text(s)


# --------------------------------------------------------------------------- building

def _run(cmd, timeout: float, what: str):
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        raise CompileError(f"{Path(cmd[0]).name} did not finish {what} within {timeout:g} s "
                           "(stopped)") from None
    except OSError as exc:
        raise CompileError(f"cannot run the C compiler {cmd[0]}: {exc.strerror or exc}") from None


def build_extension(sources, module: str, out_dir: Path, comp: Compiler, *, jobs: int | None = None,
                    timeout: float | None = None, defines: dict[str, int] | None = None) -> Path:
    """Compile *sources* (written to *out_dir*) into ``module``'s shared object.

    *sources* is a dict file name → text, or an iterable of (file name, text) pairs with
    ``kd.h`` first (:func:`iter_sources`): each unit is then compiled as soon as it comes.
    *defines* are integer macros for the module glue (``-DNAME=value``; e.g.
    ``KD_MIN_WORK``, the least work per batch thread, in :func:`kernel_cost` units).

    Returns the path of the built file. Raises :class:`CompileError` (also when a
    compiler process runs longer than *timeout* seconds, default
    :data:`COMPILE_TIMEOUT`; it is then stopped) and
    :class:`~krondyn.errors.LimitError` for sources over :data:`MAX_SOURCE_BYTES`.
    """
    from concurrent.futures import ThreadPoolExecutor

    import numpy
    timeout = COMPILE_TIMEOUT if timeout is None else float(timeout)
    streamed = not isinstance(sources, dict)
    if not streamed:
        check_source_size(sum(len(t.encode("utf-8")) for t in sources.values()), "C")
    out_dir = Path(out_dir)
    py_inc = sysconfig.get_paths()["include"]
    np_inc = numpy.get_include()
    flags = comp.flags()
    glue_defines = [f"-D{k}={int(v)}" for k, v in (defines or {}).items()]

    def compile_one(unit):
        obj = out_dir / (unit[:-2] + ".o")
        cmd = [comp.path, *unit_flags(unit, flags), "-std=gnu99", "-I", str(out_dir)]
        if unit == "kd_module.c":
            cmd += ["-pthread", *glue_defines, "-I", py_inc, "-I", np_inc]
        cmd += ["-c", str(out_dir / unit), "-o", str(obj)]
        res = _run(cmd, timeout, f"compiling {unit}")
        if res.returncode != 0:
            raise CompileError(f"{Path(comp.path).name} failed on {unit}:\n" + _tail(res.stderr))
        return obj

    if streamed:
        # units in the order they come (a long chain's biggest kernel first), on every processor
        jobs = jobs or os.cpu_count() or 1
        pool = ThreadPoolExecutor(max_workers=jobs)
        futures, size = [], 0
        try:
            for name, text in sources:
                size += len(text.encode("utf-8"))
                check_source_size(size, "C")
                (out_dir / name).write_text(text, encoding="utf-8")
                if name.endswith(".c"):
                    futures.append(pool.submit(compile_one, name))
            objs = [f.result() for f in futures]
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    else:
        for name, text in sources.items():
            (out_dir / name).write_text(text, encoding="utf-8")
        units = [name for name in sources if name.endswith(".c")]
        # the longest first (estimated), so that the pool finishes together
        units.sort(key=lambda u: -compile_cost(sources[u]))
        jobs = jobs or min(len(units), os.cpu_count() or 1)
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            objs = list(pool.map(compile_one, units))
    target = out_dir / (module + sysconfig.get_config_var("EXT_SUFFIX"))
    cmd = [comp.path, "-shared", *[str(o) for o in objs], "-o", str(target), "-pthread", "-lm"]
    if sys.platform == "darwin":
        cmd[1:2] = ["-bundle", "-undefined", "dynamic_lookup"]
    res = _run(cmd, timeout, f"linking {target.name}")
    if res.returncode != 0:
        raise CompileError(f"{Path(comp.path).name} failed to link {target.name}:\n" + _tail(res.stderr))
    for o in objs:
        o.unlink(missing_ok=True)
    return target


def _tail(text: str, lines: int = 12) -> str:
    return "\n".join(text.strip().splitlines()[-lines:])


# --------------------------------------------------------------------------- the module glue

def _template(name: str) -> str:
    """A C source of the module glue (``templates/<name>``, packaged with krondyn):
    ``common.c`` (types, argument checks, friction, Cholesky), ``batch.c`` (the batch
    driver every batch method runs through: threads, see docs/codegen.md), then ``module.c``
    (M, C, g, …) or ``extra.c`` (fk, Jacobians, derivatives), then ``tail.c``
    (the Python type and module); ``@MODULE@``, ``@PARAM_NAMES@``, ``@ROBOT@``,
    ``@VERSION@``, ``@REVOLUTE@`` and ``@DOC:name@`` are filled in."""
    from importlib.resources import files
    return files(__package__).joinpath("templates", name).read_text(encoding="utf-8")

