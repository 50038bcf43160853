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
``kd_module.c``
    the Python type ``Kernel`` (its runtime parameters, friction constants)
    with METH_FASTCALL methods ``M, C, g, MCg, tau, qdd, Mdot, dM_dq,
    friction``; each takes one state, shape (n,), or a batch, shape (N, n)
    (any array-like; float64 C-contiguous arrays are read in place), checks
    shapes and finiteness, and runs the batch loop in C with the GIL released.

Flags: ``-O2 -ffp-contract=off`` (no fused multiply-adds, so a batch gives
the same bits as a loop over single states) and ``-march=native`` where the
compiler accepts it (the cache key includes the CPU).
"""
from __future__ import annotations

import hashlib
import os
import platform
import shutil
import subprocess
import sys
import sysconfig
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import symengine as se

from ..errors import KrondynError
from .printers import C, C_VECTOR, to_source
from .program import Program

__all__ = ["Compiler", "find_compiler", "generate_sources", "build_extension", "CompileError",
           "KERNEL_ARGS", "COMPILE_TIMEOUT", "MAX_SOURCE_BYTES", "check_source_size"]

#: seconds one compiler process may run (each translation unit, and the link) before it is
#: stopped and the build fails (the NumPy backend is used instead, with a CompilerWarning)
COMPILE_TIMEOUT = 600.0
#: most bytes of generated source (C, or the NumPy backend's Python) for one model: about
#: 100 links by the spatial method (a 7-joint arm: 0.15 MB; 40 joints: 1.7 MB)
MAX_SOURCE_BYTES = 8_000_000


class CompileError(KrondynError):
    """The C compiler failed (the message ends with its last lines of output)."""


#: arguments of each kernel (besides its output), in order
KERNEL_ARGS = {
    "g": ("q", "p"),
    "kin": ("q", "p"),
    "M": ("k", "p"),
    "gk": ("k", "p"),
    "C": ("k", "qd", "p"),
    "tau": ("k", "qd", "qdd", "p"),
    "friction": ("p",),
}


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
            out.append("-march=native")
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
        res = subprocess.run([path, "-march=native", "-E", "-x", "c", os.devnull], capture_output=True,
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


def _vector_symbols(prog: Program) -> set:
    """Symbols holding vector data in the vector kernel: inputs other than p,
    and temporaries that depend on them."""
    vec = {s for s, (arr, _) in prog.symbols.items() if arr in ("q", "qd", "qdd", "k")}
    for s, e in prog.temps:
        if e.free_symbols & vec:
            vec.add(s)
    return vec


def emit_kernel(prog: Program, name: str, *, vector: bool, static: bool = False) -> str:
    """The C function of one kernel: scalar ``double`` or vector ``kd_v``."""
    args = KERNEL_ARGS[prog.name]
    T = "kd_v" if vector else "double"
    sym = _spell(prog, vector)
    params = []
    for a in args:
        params.append(f"const double *restrict {a}" if a == "p" or not vector else f"const kd_v *restrict {a}")
    params.append(f"{T} *restrict out")
    head = "static " if static else "KD_HIDDEN "
    lines = [f"{head}void {name}({', '.join(params)})", "{"]
    used = set()
    for _, e in prog.temps:
        used |= e.free_symbols
    for e in prog.outputs:
        used |= e.free_symbols
    for a in args:
        if not any(prog.symbols.get(s, ("", 0))[0] == a for s in used):
            lines.append(f"    (void){a};")
    if vector:
        vsyms = _vector_symbols(prog)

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
    else:
        for s, e in prog.temps:
            lines.append(f"    const double {sym(s)} = {to_source(e, C, sym)};")
        for j, e in enumerate(prog.outputs):
            lines.append(f"    out[{j}] = {to_source(e, C, sym)};")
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
#if defined(__GNUC__)
#define KD_HIDDEN __attribute__((visibility("hidden")))
#else
#define KD_HIDDEN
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


def _prototype(name: str, kernel: str, vector: bool) -> str:
    args = KERNEL_ARGS[kernel]
    T = "kd_v" if vector else "double"
    params = [f"const double *restrict {a}" if a == "p" or not vector else f"const kd_v *restrict {a}" for a in args]
    params.append(f"{T} *restrict out")
    return f"KD_HIDDEN void {name}({', '.join(params)});"


def generate_sources(programs: dict[str, Program], *, n: int, m: int, module: str, robot_name: str,
                     param_names: tuple[str, ...], version: str) -> dict[str, str]:
    """The C sources of the extension module ``module`` (file name → text)."""
    nk = dict(programs["kin"].groups)["k"]
    nu = n * (n + 1) // 2
    protos = [_prototype(f"kd_{k}", k, False) for k in KERNEL_ARGS]
    protos.append("#if KD_W > 1")
    protos += [_prototype(f"kv_{k}", k, True) for k in KERNEL_ARGS if k != "friction"]
    protos.append("#endif")
    header = _HEADER.format(version=version, robot=_c_comment(robot_name), n=n, m=m, m_alloc=max(m, 1),
                            nk=nk, nk_alloc=max(nk, 1), nu=nu, prototypes="\n".join(protos))
    out = {"kd.h": header}
    # Kernels packed into translation units of about equal size, so that the
    # compiler runs in parallel on a big robot and starts few processes on a small one.
    texts = [(f"kd_{k}", emit_kernel(programs[k], f"kd_{k}", vector=False)) for k in KERNEL_ARGS]
    texts += [(f"kv_{k}", "#if KD_W > 1\n" + emit_kernel(programs[k], f"kv_{k}", vector=True) + "\n#endif")
              for k in KERNEL_ARGS if k != "friction"]
    total = sum(len(t) for _, t in texts)
    limit = max(40000, total // 6)
    units: list[list] = []
    for name, text in sorted(texts, key=lambda x: -len(x[1])):
        for unit in units:
            if unit[0] + len(text) <= limit:
                unit[0] += len(text)
                unit[1].append(text)
                break
        else:
            units.append([len(text), [text]])
    for i, (_, parts) in enumerate(units):
        body = ['#include "kd.h"', "#if KD_W > 1", _VECTOR_HELPERS, "#endif"] + parts
        out[f"kd_kernels_{i}.c"] = "\n\n".join(body) + "\n"
    names = ", ".join(_c_string(s) for s in param_names) or "0"
    out["kd_module.c"] = _MODULE.replace("@MODULE@", module).replace("@PARAM_NAMES@", names) \
        .replace("@ROBOT@", _c_string(robot_name)).replace("@VERSION@", version)
    return out


def _c_string(s: str) -> str:
    from .escape import c_string
    return c_string(s)


def _c_comment(s: str) -> str:
    from .escape import c_text
    return c_text(s)


# --------------------------------------------------------------------------- building

def check_source_size(size: int, language: str) -> None:
    """Raise :class:`~krondyn.errors.LimitError` if *size* bytes of generated *language*
    source exceed :data:`MAX_SOURCE_BYTES` (a compiler would take many minutes)."""
    if size > MAX_SOURCE_BYTES:
        from ..errors import LimitError
        raise LimitError(f"the generated {language} source is {size / 1e6:.1f} MB, more than the limit of "
                         f"{MAX_SOURCE_BYTES / 1e6:.0f} MB: use method='spatial' (not 'closed-form'), fewer "
                         "runtime parameters (free=), or fewer links (a shorter chain, URDF --tip); "
                         "see docs/security.md")


def _run(cmd, timeout: float, what: str):
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        raise CompileError(f"{Path(cmd[0]).name} did not finish {what} within {timeout:g} s "
                           "(stopped)") from None
    except OSError as exc:
        raise CompileError(f"cannot run the C compiler {cmd[0]}: {exc.strerror or exc}") from None


def build_extension(sources: dict[str, str], module: str, out_dir: Path, comp: Compiler, *, jobs: int | None = None,
                    timeout: float | None = None) -> Path:
    """Compile *sources* (written to *out_dir*) into ``module``'s shared object.

    Returns the path of the built file. Raises :class:`CompileError` (also when a
    compiler process runs longer than *timeout* seconds, default
    :data:`COMPILE_TIMEOUT`; it is then stopped) and
    :class:`~krondyn.errors.LimitError` for sources over :data:`MAX_SOURCE_BYTES`.
    """
    from concurrent.futures import ThreadPoolExecutor

    import numpy
    timeout = COMPILE_TIMEOUT if timeout is None else float(timeout)
    check_source_size(sum(len(t.encode("utf-8")) for t in sources.values()), "C")
    out_dir = Path(out_dir)
    for name, text in sources.items():
        (out_dir / name).write_text(text, encoding="utf-8")
    py_inc = sysconfig.get_paths()["include"]
    np_inc = numpy.get_include()
    flags = comp.flags()
    units = [name for name in sources if name.endswith(".c")]
    # the biggest first, so that the pool finishes together
    units.sort(key=lambda u: -len(sources[u]))

    def compile_one(unit):
        obj = out_dir / (unit[:-2] + ".o")
        cmd = [comp.path, *flags, "-std=gnu99", "-I", str(out_dir)]
        if unit == "kd_module.c":
            # the glue (argument checks, copies) needs no -O2, and compiles in half the time
            cmd = [("-O1" if f == "-O2" else f) for f in cmd] + ["-I", py_inc, "-I", np_inc]
        cmd += ["-c", str(out_dir / unit), "-o", str(obj)]
        res = _run(cmd, timeout, f"compiling {unit}")
        if res.returncode != 0:
            raise CompileError(f"{Path(comp.path).name} failed on {unit}:\n" + _tail(res.stderr))
        return obj

    jobs = jobs or min(len(units), os.cpu_count() or 1)
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        objs = list(pool.map(compile_one, units))
    target = out_dir / (module + sysconfig.get_config_var("EXT_SUFFIX"))
    cmd = [comp.path, "-shared", *[str(o) for o in objs], "-o", str(target), "-lm"]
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

_MODULE = r"""/* krondyn @VERSION@: Python extension module for @ROBOT@; generated, do not edit. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <string.h>
#include "kd.h"

static PyObject *StateError = NULL;
static const char *const param_names[KD_NPA] = {@PARAM_NAMES@};

typedef struct {
    PyObject_HEAD
    double p[KD_NPA];
    double fr[3 * KD_N];
    int complete;            /* every default parameter value is a number */
} Kernel;

/* ---- friction: viscous*qd + (Tc+ if qd > 0, Tc- if qd < 0, 0 at rest) */
static void friction_one(const double *fr, const double *qd, double *out)
{
    for (int i = 0; i < KD_N; i++) {
        double c = qd[i] > 0 ? fr[KD_N + i] : (qd[i] < 0 ? fr[2 * KD_N + i] : 0.0);
        out[i] = fr[i] * qd[i] + c;
    }
}

static int has_friction(const double *fr)
{
    for (int i = 0; i < 3 * KD_N; i++)
        if (fr[i] != 0.0) return 1;
    return 0;
}

static void sym_full(const double *mu, double *M)
{
    int u = 0;
    for (int i = 0; i < KD_N; i++)
        for (int j = i; j < KD_N; j++, u++) { M[i * KD_N + j] = mu[u]; M[j * KD_N + i] = mu[u]; }
}

/* Cholesky solve M x = b in place (M overwritten by L). 0 on success. */
static int chol_solve(double *M, double *b)
{
    for (int j = 0; j < KD_N; j++) {
        double d = M[j * KD_N + j];
        for (int k = 0; k < j; k++) d -= M[j * KD_N + k] * M[j * KD_N + k];
        if (!(d > 0.0)) return -1;
        d = sqrt(d);
        M[j * KD_N + j] = d;
        for (int i = j + 1; i < KD_N; i++) {
            double s = M[i * KD_N + j];
            for (int k = 0; k < j; k++) s -= M[i * KD_N + k] * M[j * KD_N + k];
            M[i * KD_N + j] = s / d;
        }
    }
    for (int i = 0; i < KD_N; i++) {            /* L y = b */
        double s = b[i];
        for (int k = 0; k < i; k++) s -= M[i * KD_N + k] * b[k];
        b[i] = s / M[i * KD_N + i];
    }
    for (int i = KD_N - 1; i >= 0; i--) {       /* L^T x = y */
        double s = b[i];
        for (int k = i + 1; k < KD_N; k++) s -= M[k * KD_N + i] * b[k];
        b[i] = s / M[i * KD_N + i];
    }
    return 0;
}

/* ---- one state (scalar kernels) and blocks of KD_W states (vector kernels) */
typedef struct { const double *in[3]; double *out[3]; const double *p; const double *fr; int fric; npy_intp bad; } Job;

static void one_M(const double *const *in, double *const *out, const Job *j)
{
    double k[KD_NKA], mu[KD_NU];
    kd_kin(in[0], j->p, k); kd_M(k, j->p, mu); sym_full(mu, out[0]);
}
static void one_g(const double *const *in, double *const *out, const Job *j) { kd_g(in[0], j->p, out[0]); }
static void one_C(const double *const *in, double *const *out, const Job *j)
{
    double k[KD_NKA];
    kd_kin(in[0], j->p, k); kd_C(k, in[1], j->p, out[0]);
}
static void one_MCg(const double *const *in, double *const *out, const Job *j)
{
    double k[KD_NKA], mu[KD_NU];
    kd_kin(in[0], j->p, k); kd_M(k, j->p, mu); sym_full(mu, out[0]);
    kd_C(k, in[1], j->p, out[1]); kd_gk(k, j->p, out[2]);
}
static void one_tau(const double *const *in, double *const *out, const Job *j)
{
    double k[KD_NKA];
    kd_kin(in[0], j->p, k); kd_tau(k, in[1], in[2], j->p, out[0]);
    if (j->fric) {
        double f[KD_N];
        friction_one(j->fr, in[1], f);
        for (int i = 0; i < KD_N; i++) out[0][i] += f[i];
    }
}
static void one_Mdot(const double *const *in, double *const *out, const Job *j)
{
    double k[KD_NKA], C[KD_N * KD_N];
    kd_kin(in[0], j->p, k); kd_C(k, in[1], j->p, C);
    for (int a = 0; a < KD_N; a++)
        for (int b = 0; b < KD_N; b++) out[0][a * KD_N + b] = C[a * KD_N + b] + C[b * KD_N + a];
}
static void one_dM(const double *const *in, double *const *out, const Job *j)
{
    /* dM/dq_k = C(q, e_k) + C(q, e_k)^T (from Mdot = C + C^T); Definition 2:
       column b*n + k of row a holds dM_ab/dq_k. */
    double k[KD_NKA], C[KD_N * KD_N], e[KD_N];
    kd_kin(in[0], j->p, k);
    for (int c = 0; c < KD_N; c++) {
        memset(e, 0, sizeof e); e[c] = 1.0;
        kd_C(k, e, j->p, C);
        for (int a = 0; a < KD_N; a++)
            for (int b = 0; b < KD_N; b++)
                out[0][a * KD_N * KD_N + b * KD_N + c] = C[a * KD_N + b] + C[b * KD_N + a];
    }
}
static int qdd_solve(double *M, const double *tau, const double *bias, double *qdd)
{
    for (int i = 0; i < KD_N; i++) qdd[i] = tau[i] - bias[i];
    return chol_solve(M, qdd);
}
static void one_qdd(const double *const *in, double *const *out, Job *j, npy_intp index)
{
    double k[KD_NKA], mu[KD_NU], M[KD_N * KD_N], bias[KD_N], zero[KD_N];
    memset(zero, 0, sizeof zero);
    kd_kin(in[0], j->p, k); kd_M(k, j->p, mu); sym_full(mu, M);
    kd_tau(k, in[1], zero, j->p, bias);
    if (j->fric) {
        double f[KD_N];
        friction_one(j->fr, in[1], f);
        for (int i = 0; i < KD_N; i++) bias[i] += f[i];
    }
    if (qdd_solve(M, in[2], bias, out[0]) != 0 && j->bad < 0) j->bad = index;
}
static void one_friction(const double *const *in, double *const *out, const Job *j) { friction_one(j->fr, in[0], out[0]); }

#if KD_W > 1
static void gather(const double *x, kd_v *v)
{
    for (int i = 0; i < KD_N; i++) for (int l = 0; l < KD_W; l++) v[i][l] = x[l * KD_N + i];
}
static void scatter(const kd_v *v, int size, double *x)
{
    for (int l = 0; l < KD_W; l++) for (int i = 0; i < size; i++) x[l * size + i] = v[i][l];
}
static void scatter_sym(const kd_v *mu, double *x)
{
    for (int l = 0; l < KD_W; l++) {
        int u = 0;
        double *M = x + l * KD_N * KD_N;
        for (int i = 0; i < KD_N; i++)
            for (int j = i; j < KD_N; j++, u++) { M[i * KD_N + j] = mu[u][l]; M[j * KD_N + i] = mu[u][l]; }
    }
}
static void blk_M(const double *const *in, double *const *out, const Job *j)
{
    kd_v q[KD_N], k[KD_NKA], mu[KD_NU];
    gather(in[0], q); kv_kin(q, j->p, k); kv_M(k, j->p, mu); scatter_sym(mu, out[0]);
}
static void blk_g(const double *const *in, double *const *out, const Job *j)
{
    kd_v q[KD_N], g[KD_N];
    gather(in[0], q); kv_g(q, j->p, g); scatter(g, KD_N, out[0]);
}
static void blk_C(const double *const *in, double *const *out, const Job *j)
{
    kd_v q[KD_N], qd[KD_N], k[KD_NKA], C[KD_N * KD_N];
    gather(in[0], q); gather(in[1], qd); kv_kin(q, j->p, k); kv_C(k, qd, j->p, C); scatter(C, KD_N * KD_N, out[0]);
}
static void blk_MCg(const double *const *in, double *const *out, const Job *j)
{
    kd_v q[KD_N], qd[KD_N], k[KD_NKA], mu[KD_NU], C[KD_N * KD_N], g[KD_N];
    gather(in[0], q); gather(in[1], qd); kv_kin(q, j->p, k);
    kv_M(k, j->p, mu); kv_C(k, qd, j->p, C); kv_gk(k, j->p, g);
    scatter_sym(mu, out[0]); scatter(C, KD_N * KD_N, out[1]); scatter(g, KD_N, out[2]);
}
static void blk_tau(const double *const *in, double *const *out, const Job *j)
{
    kd_v q[KD_N], qd[KD_N], qdd[KD_N], k[KD_NKA], t[KD_N];
    gather(in[0], q); gather(in[1], qd); gather(in[2], qdd); kv_kin(q, j->p, k);
    kv_tau(k, qd, qdd, j->p, t); scatter(t, KD_N, out[0]);
    if (j->fric)
        for (int l = 0; l < KD_W; l++) {
            double f[KD_N];
            friction_one(j->fr, in[1] + l * KD_N, f);
            for (int i = 0; i < KD_N; i++) out[0][l * KD_N + i] += f[i];
        }
}
static void blk_qdd(const double *const *in, double *const *out, Job *j, npy_intp index)
{
    kd_v q[KD_N], qd[KD_N], zero[KD_N], k[KD_NKA], mu[KD_NU], bias[KD_N];
    double Ms[KD_W * KD_N * KD_N], b[KD_W * KD_N];
    memset(zero, 0, sizeof zero);
    gather(in[0], q); gather(in[1], qd); kv_kin(q, j->p, k);
    kv_M(k, j->p, mu); kv_tau(k, qd, zero, j->p, bias);
    scatter_sym(mu, Ms); scatter(bias, KD_N, b);
    for (int l = 0; l < KD_W; l++) {
        if (j->fric) {
            double f[KD_N];
            friction_one(j->fr, in[1] + l * KD_N, f);
            for (int i = 0; i < KD_N; i++) b[l * KD_N + i] += f[i];
        }
        if (qdd_solve(Ms + l * KD_N * KD_N, in[2] + l * KD_N, b + l * KD_N, out[0] + l * KD_N) != 0 && j->bad < 0)
            j->bad = index + l;
    }
}
#endif

/* ---- argument handling */
typedef struct { PyArrayObject *arr; const double *data; } In;

static int fail(const char *fn, const char *arg, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    PyOS_vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    PyErr_Format(StateError ? StateError : PyExc_ValueError, "%s: %s: %s", fn, arg, msg);
    return -1;
}

/* A float64 C-contiguous array of shape (n,) or (N, n); all states of one call alike. */
static int get_state(const char *fn, const char *arg, PyObject *obj, int *ndim, npy_intp *N, In *in)
{
    PyArrayObject *a;
    if (obj == NULL || obj == Py_None) return fail(fn, arg, "missing");
    if (PyArray_Check(obj) && PyArray_TYPE((PyArrayObject *)obj) == NPY_DOUBLE
        && PyArray_ISCARRAY_RO((PyArrayObject *)obj) && PyArray_ISNOTSWAPPED((PyArrayObject *)obj)) {
        Py_INCREF(obj);
        a = (PyArrayObject *)obj;
    } else {
        a = (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, 0, 0, NPY_ARRAY_IN_ARRAY);
        if (a == NULL) {
            PyErr_Clear();
            return fail(fn, arg, "not an array of numbers");
        }
    }
    int nd = PyArray_NDIM(a);
    npy_intp *dims = PyArray_DIMS(a);
    if ((nd != 1 && nd != 2) || dims[nd - 1] != KD_N) {
        char shape[120] = "";
        for (int d = 0; d < nd && d < 6; d++) {
            size_t len = strlen(shape);
            PyOS_snprintf(shape + len, sizeof shape - len, d ? ", %" NPY_INTP_FMT : "%" NPY_INTP_FMT, dims[d]);
        }
        Py_DECREF(a);
        return fail(fn, arg, "expected shape (%d,) or (N, %d), got (%s%s)", KD_N, KD_N, shape, nd == 1 ? "," : "");
    }
    npy_intp count = nd == 2 ? dims[0] : 1;
    if (*ndim == 0) { *ndim = nd; *N = count; }
    else if (*ndim != nd || *N != count) {
        Py_DECREF(a);
        if (*ndim == 1) return fail(fn, arg, "expected shape (%d,) like the first argument", KD_N);
        return fail(fn, arg, "expected shape (%" NPY_INTP_FMT ", %d) like the first argument", *N, KD_N);
    }
    const double *x = (const double *)PyArray_DATA(a);
    npy_intp total = count * KD_N;
    for (npy_intp i = 0; i < total; i++)
        if (!isfinite(x[i])) {
            Py_DECREF(a);
            if (nd == 1) return fail(fn, arg, "entry %" NPY_INTP_FMT " is not finite", i);
            return fail(fn, arg, "entry [%" NPY_INTP_FMT ", %" NPY_INTP_FMT "] is not finite", i / KD_N, i % KD_N);
        }
    in->arr = a; in->data = x;
    return 0;
}

/* params=None: the kernel's values; else an array of KD_NP finite numbers. */
static int get_params(Kernel *self, const char *fn, PyObject *obj, double *pbuf, double *frbuf, Job *job)
{
    if (obj == NULL || obj == Py_None) {
        if (!self->complete) {
            for (int i = 0; i < KD_NP; i++)
                if (isnan(self->p[i])) return fail(fn, "params", "no value for %s: pass params=", param_names[i]);
        }
        job->p = self->p; job->fr = self->fr;
    } else {
        PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, 0, 0, NPY_ARRAY_IN_ARRAY);
        if (a == NULL) { PyErr_Clear(); return fail(fn, "params", "not an array of numbers"); }
        if (PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != KD_NP) {
            Py_DECREF(a);
            return fail(fn, "params", "expected %d values (the names in free)", KD_NP);
        }
        const double *x = (const double *)PyArray_DATA(a);
        for (int i = 0; i < KD_NP; i++) {
            if (!isfinite(x[i])) { Py_DECREF(a); return fail(fn, "params", "%s is not finite", param_names[i]); }
            pbuf[i] = x[i];
        }
        Py_DECREF(a);
        kd_friction(pbuf, frbuf);
        job->p = pbuf; job->fr = frbuf;
    }
    job->fric = has_friction(job->fr);
    return 0;
}

/* Match positional and keyword arguments to names[0..nreq-1] and "params". */
static int parse(const char *fn, PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames,
                 int nreq, const char *const *names, PyObject **slots)
{
    for (int i = 0; i <= nreq; i++) slots[i] = NULL;
    if (nargs > nreq) {
        PyErr_Format(PyExc_TypeError, "%s() takes %d positional arguments but %zd were given", fn, nreq, nargs);
        return -1;
    }
    for (Py_ssize_t i = 0; i < nargs; i++) slots[i] = args[i];
    if (kwnames) {
        Py_ssize_t nk = PyTuple_GET_SIZE(kwnames);
        for (Py_ssize_t i = 0; i < nk; i++) {
            const char *key = PyUnicode_AsUTF8(PyTuple_GET_ITEM(kwnames, i));
            if (key == NULL) return -1;
            int found = -1;
            if (strcmp(key, "params") == 0) found = nreq;
            for (int r = 0; r < nreq && found < 0; r++) if (strcmp(key, names[r]) == 0) found = r;
            if (found < 0) {
                PyErr_Format(PyExc_TypeError, "%s() got an unexpected keyword argument '%s'", fn, key);
                return -1;
            }
            if (slots[found] != NULL) {
                PyErr_Format(PyExc_TypeError, "%s() got multiple values for argument '%s'", fn, key);
                return -1;
            }
            slots[found] = args[nargs + i];
        }
    }
    for (int r = 0; r < nreq; r++)
        if (slots[r] == NULL) {
            PyErr_Format(PyExc_TypeError, "%s() missing required argument '%s'", fn, names[r]);
            return -1;
        }
    return 0;
}

typedef void (*one_fn)(const double *const *, double *const *, const Job *);
typedef void (*qdd_fn)(const double *const *, double *const *, Job *, npy_intp);

/* Evaluate a method: nin state arguments, nout outputs of the given sizes (per state). */
static PyObject *run(Kernel *self, const char *fn, PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames,
                     int nin, const char *const *names, int nout, const int *osize, const int *ondim, const npy_intp (*oshape)[2],
                     one_fn one, one_fn blk, qdd_fn qone, qdd_fn qblk)
{
    PyObject *slots[4];
    In in[3] = {{0}};
    PyArrayObject *out[3] = {0};
    double pbuf[KD_NPA], frbuf[3 * KD_N];
    Job job;
    int ndim = 0;
    npy_intp N = 0;
    PyObject *result = NULL;
    if (parse(fn, args, nargs, kwnames, nin, names, slots) < 0) return NULL;
    for (int i = 0; i < nin; i++)
        if (get_state(fn, names[i], slots[i], &ndim, &N, &in[i]) < 0) goto done;
    if (get_params(self, fn, slots[nin], pbuf, frbuf, &job) < 0) goto done;
    job.bad = -1;
    for (int o = 0; o < nout; o++) {
        npy_intp dims[3];
        int nd = 0;
        if (ndim == 2) dims[nd++] = N;
        for (int d = 0; d < ondim[o]; d++) dims[nd++] = oshape[o][d];
        out[o] = (PyArrayObject *)PyArray_SimpleNew(nd, dims, NPY_DOUBLE);
        if (out[o] == NULL) goto done;
    }
    for (int i = 0; i < nin; i++) job.in[i] = in[i].data;
    for (int o = 0; o < nout; o++) job.out[o] = (double *)PyArray_DATA(out[o]);
    if (ndim == 1) {
        if (qone) qone(job.in, job.out, &job, 0); else one(job.in, job.out, &job);
    } else {
        Py_BEGIN_ALLOW_THREADS
        npy_intp b = 0;
        const double *ip[3];
        double *op[3];
#if KD_W > 1
        if (blk || qblk)
            for (; b + KD_W <= N; b += KD_W) {
                for (int i = 0; i < nin; i++) ip[i] = job.in[i] + b * KD_N;
                for (int o = 0; o < nout; o++) op[o] = job.out[o] + b * osize[o];
                if (qblk) qblk(ip, op, &job, b); else blk(ip, op, &job);
            }
#endif
        for (; b < N; b++) {
            for (int i = 0; i < nin; i++) ip[i] = job.in[i] + b * KD_N;
            for (int o = 0; o < nout; o++) op[o] = job.out[o] + b * osize[o];
            if (qone) qone(ip, op, &job, b); else one(ip, op, &job);
        }
        Py_END_ALLOW_THREADS
    }
    if (job.bad >= 0) {
        if (ndim == 1) fail(fn, "q", "M(q) is not positive definite");
        else fail(fn, "q", "M(q) is not positive definite at state %" NPY_INTP_FMT, job.bad);
        goto done;
    }
    if (nout == 1) { result = (PyObject *)out[0]; out[0] = NULL; }
    else {
        result = PyTuple_New(nout);
        if (result)
            for (int o = 0; o < nout; o++) { PyTuple_SET_ITEM(result, o, (PyObject *)out[o]); out[o] = NULL; }
    }
done:
    for (int i = 0; i < 3; i++) { Py_XDECREF(in[i].arr); Py_XDECREF(out[i]); }
    return result;
}

#if KD_W > 1
#define BLK(x) x
#else
#define BLK(x) NULL
#endif
static const char *const A_q[] = {"q"}, *const A_qqd[] = {"q", "qd"}, *const A_qqdqdd[] = {"q", "qd", "qdd"},
                  *const A_qqdtau[] = {"q", "qd", "tau"}, *const A_qd[] = {"qd"};
static const int NN = KD_N * KD_N, N1 = KD_N, NNN = KD_N * KD_N * KD_N;
static const npy_intp S_nn[1][2] = {{KD_N, KD_N}}, S_n[1][2] = {{KD_N, 0}}, S_dm[1][2] = {{KD_N, KD_N * KD_N}};
static const npy_intp S_mcg[3][2] = {{KD_N, KD_N}, {KD_N, KD_N}, {KD_N, 0}};

static PyObject *m_M(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {NN}, nd[1] = {2}; return run((Kernel *)s, "M", a, n, k, 1, A_q, 1, sz, nd, S_nn, one_M, BLK(blk_M), NULL, NULL); }
static PyObject *m_g(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {N1}, nd[1] = {1}; return run((Kernel *)s, "g", a, n, k, 1, A_q, 1, sz, nd, S_n, one_g, BLK(blk_g), NULL, NULL); }
static PyObject *m_C(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {NN}, nd[1] = {2}; return run((Kernel *)s, "C", a, n, k, 2, A_qqd, 1, sz, nd, S_nn, one_C, BLK(blk_C), NULL, NULL); }
static PyObject *m_MCg(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[3] = {NN, NN, N1}, nd[3] = {2, 2, 1}; return run((Kernel *)s, "MCg", a, n, k, 2, A_qqd, 3, sz, nd, S_mcg, one_MCg, BLK(blk_MCg), NULL, NULL); }
static PyObject *m_tau(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {N1}, nd[1] = {1}; return run((Kernel *)s, "tau", a, n, k, 3, A_qqdqdd, 1, sz, nd, S_n, one_tau, BLK(blk_tau), NULL, NULL); }
static PyObject *m_qdd(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {N1}, nd[1] = {1}; return run((Kernel *)s, "qdd", a, n, k, 3, A_qqdtau, 1, sz, nd, S_n, NULL, NULL, one_qdd, BLK(blk_qdd)); }
static PyObject *m_Mdot(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {NN}, nd[1] = {2}; return run((Kernel *)s, "Mdot", a, n, k, 2, A_qqd, 1, sz, nd, S_nn, one_Mdot, NULL, NULL, NULL); }
static PyObject *m_dM(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {NNN}, nd[1] = {2}; return run((Kernel *)s, "dM_dq", a, n, k, 1, A_q, 1, sz, nd, S_dm, one_dM, NULL, NULL, NULL); }
static PyObject *m_friction(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {N1}, nd[1] = {1}; return run((Kernel *)s, "friction", a, n, k, 1, A_qd, 1, sz, nd, S_n, one_friction, NULL, NULL, NULL); }

static PyMethodDef kernel_methods[] = {
    {"M", (PyCFunction)(void (*)(void))m_M, METH_FASTCALL | METH_KEYWORDS, "M(q, *, params=None): inertia matrix, (n, n) or (N, n, n)."},
    {"C", (PyCFunction)(void (*)(void))m_C, METH_FASTCALL | METH_KEYWORDS, "C(q, qd, *, params=None): Coriolis matrix (52), (n, n) or (N, n, n)."},
    {"g", (PyCFunction)(void (*)(void))m_g, METH_FASTCALL | METH_KEYWORDS, "g(q, *, params=None): gravity vector (45), (n,) or (N, n)."},
    {"MCg", (PyCFunction)(void (*)(void))m_MCg, METH_FASTCALL | METH_KEYWORDS, "MCg(q, qd, *, params=None): (M, C, g) in one call."},
    {"tau", (PyCFunction)(void (*)(void))m_tau, METH_FASTCALL | METH_KEYWORDS, "tau(q, qd, qdd, *, params=None): M qdd + C qd + g + friction."},
    {"qdd", (PyCFunction)(void (*)(void))m_qdd, METH_FASTCALL | METH_KEYWORDS, "qdd(q, qd, tau, *, params=None): forward dynamics (Cholesky solve)."},
    {"Mdot", (PyCFunction)(void (*)(void))m_Mdot, METH_FASTCALL | METH_KEYWORDS, "Mdot(q, qd, *, params=None): dM/dt = C + C^T."},
    {"dM_dq", (PyCFunction)(void (*)(void))m_dM, METH_FASTCALL | METH_KEYWORDS, "dM_dq(q, *, params=None): dM/dq in the layout of Definition 2, (n, n^2)."},
    {"friction", (PyCFunction)(void (*)(void))m_friction, METH_FASTCALL | METH_KEYWORDS, "friction(qd, *, params=None): viscous qd + Coulomb."},
    {NULL, NULL, 0, NULL}
};

static int kernel_init(Kernel *self, PyObject *args, PyObject *kwds)
{
    PyObject *obj = NULL;
    static char *kw[] = {"params", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "|O", kw, &obj)) return -1;
    for (int i = 0; i < KD_NPA; i++) self->p[i] = NAN;
    if (KD_NP > 0) {
        if (obj == NULL) { PyErr_SetString(PyExc_TypeError, "Kernel() needs params"); return -1; }
        PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, 1, 1, NPY_ARRAY_IN_ARRAY);
        if (a == NULL) return -1;
        if (PyArray_DIM(a, 0) != KD_NP) {
            Py_DECREF(a);
            PyErr_Format(PyExc_ValueError, "params: expected %d values", KD_NP);
            return -1;
        }
        memcpy(self->p, PyArray_DATA(a), KD_NP * sizeof(double));
        Py_DECREF(a);
    }
    self->complete = 1;
    for (int i = 0; i < KD_NP; i++) if (isnan(self->p[i])) self->complete = 0;
    kd_friction(self->p, self->fr);
    return 0;
}

static PyObject *kernel_params(Kernel *self, void *closure)
{
    npy_intp d[1] = {KD_NP};
    (void)closure;
    PyObject *a = PyArray_SimpleNew(1, d, NPY_DOUBLE);
    if (a && KD_NP) memcpy(PyArray_DATA((PyArrayObject *)a), self->p, KD_NP * sizeof(double));
    return a;
}

static PyGetSetDef kernel_getset[] = {
    {"params", (getter)kernel_params, NULL, "the default parameter values", NULL},
    {NULL, NULL, NULL, NULL, NULL}
};

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "@MODULE@.Kernel",
    .tp_basicsize = sizeof(Kernel),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Compiled kernels of one robot (krondyn); see krondyn.codegen.NumericModel.",
    .tp_methods = kernel_methods,
    .tp_getset = kernel_getset,
    .tp_init = (initproc)kernel_init,
    .tp_new = PyType_GenericNew,
};

static struct PyModuleDef moduledef = {PyModuleDef_HEAD_INIT, "@MODULE@", "krondyn generated kernels", -1,
                                       NULL, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit_@MODULE@(void)
{
    import_array();
    if (PyType_Ready(&KernelType) < 0) return NULL;
    PyObject *m = PyModule_Create(&moduledef);
    if (m == NULL) return NULL;
    PyObject *errors = PyImport_ImportModule("krondyn.errors");
    if (errors) { StateError = PyObject_GetAttrString(errors, "StateError"); Py_DECREF(errors); }
    if (StateError == NULL) PyErr_Clear();
    Py_INCREF(&KernelType);
    if (PyModule_AddObject(m, "Kernel", (PyObject *)&KernelType) < 0) { Py_DECREF(&KernelType); Py_DECREF(m); return NULL; }
    PyModule_AddIntConstant(m, "n", KD_N);
    PyModule_AddIntConstant(m, "nparams", KD_NP);
    PyModule_AddIntConstant(m, "width", KD_W);
    return m;
}
"""
