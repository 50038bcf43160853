/* krondyn 0.1.0: Python extension module for "random"; generated, do not edit. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <string.h>
#include "kd.h"

static PyObject *StateError = NULL;
static const char *const param_names[KD_NPA] = {0};
/* the friction constants (kd_friction): rows viscous, Tc+, Tc-, phi1, phi2, phi3, each KD_N */
#define KD_NFR (6 * KD_N)

typedef struct {
    PyObject_HEAD
    double p[KD_NPA];
    double fr[KD_NFR];
    int complete;            /* every default parameter value is a number */
    int threads;             /* threads for batches: 0 = every processor */
    PyObject *front;         /* extra part: the Python front that resolves named frames, or NULL */
} Kernel;

/* ---- friction: viscous*qd + (Tc+ if qd > 0, Tc- if qd < 0, 0 at rest)
   + phi1/2 (tanh(phi2 (qd + phi3)/2) - tanh(phi2 phi3/2)), the sigmoid
   phi1/(1 + exp(-phi2 (qd + phi3))) - phi1/(1 + exp(-phi2 phi3)) in a form that cannot overflow */
static void friction_one(const double *fr, const double *qd, double *out)
{
    for (int i = 0; i < KD_N; i++) {
        double c = qd[i] > 0 ? fr[KD_N + i] : (qd[i] < 0 ? fr[2 * KD_N + i] : 0.0);
        out[i] = fr[i] * qd[i] + c;
        if (fr[3 * KD_N + i] != 0.0) {
            const double a = 0.5 * fr[4 * KD_N + i];
            out[i] += 0.5 * fr[3 * KD_N + i] * (tanh(a * (qd[i] + fr[5 * KD_N + i])) - tanh(a * fr[5 * KD_N + i]));
        }
    }
}

/* d friction_i / d qd_i: viscous + phi1 phi2/4 (1 - tanh^2(phi2 (qd + phi3)/2)) (the Coulomb term is
   piecewise constant in qd: its derivative, 0, is taken at qd = 0 too) */
static double friction_dqd(const double *fr, const double *qd, int i)
{
    double d = fr[i];
    if (fr[3 * KD_N + i] != 0.0) {
        const double t = tanh(0.5 * fr[4 * KD_N + i] * (qd[i] + fr[5 * KD_N + i]));
        d += 0.25 * fr[3 * KD_N + i] * (fr[4 * KD_N + i] * ((1.0 - t) * (1.0 + t)));
    }
    return d;
}

static int has_friction(const double *fr)
{
    for (int i = 0; i < KD_NFR; i++)
        if (fr[i] != 0.0) return 1;
    return 0;
}

static void sym_full(const double *mu, double *M)
{
    int u = 0;
    for (int i = 0; i < KD_N; i++)
        for (int j = i; j < KD_N; j++, u++) { M[i * KD_N + j] = mu[u]; M[j * KD_N + i] = mu[u]; }
}

/* Cholesky factor L (lower, in place) of M; 0 on success. */
static int chol_factor(double *M)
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
    return 0;
}

/* x = (L L^T)^-1 b (b and x read and written with strides bs and xs; they may be the same). */
static void chol_apply(const double *L, const double *b, int bs, double *x, int xs)
{
    double y[KD_N];
    for (int i = 0; i < KD_N; i++) {            /* L y = b */
        double s = b[i * bs];
        for (int k = 0; k < i; k++) s -= L[i * KD_N + k] * y[k];
        y[i] = s / L[i * KD_N + i];
    }
    for (int i = KD_N - 1; i >= 0; i--) {       /* L^T x = y */
        double s = y[i];
        for (int k = i + 1; k < KD_N; k++) s -= L[k * KD_N + i] * y[k];
        y[i] = s / L[i * KD_N + i];
    }
    for (int i = 0; i < KD_N; i++) x[i * xs] = y[i];
}

/* Cholesky solve M x = b in place (M overwritten by L). 0 on success. */
static int chol_solve(double *M, double *b)
{
    if (chol_factor(M) != 0) return -1;
    chol_apply(M, b, 1, b, 1);
    return 0;
}

/* ---- one state (scalar kernels) and blocks of KD_W states (vector kernels) */
typedef struct { const double *in[3]; double *out[3]; const double *p; const double *fr; int fric; int link; npy_intp bad; } Job;

/* out += friction(qd) (one state), if the robot has friction */
static void add_friction(const Job *j, const double *qd, double *out)
{
    if (!j->fric) return;
    double f[KD_N];
    friction_one(j->fr, qd, f);
    for (int i = 0; i < KD_N; i++) out[i] += f[i];
}

/* D += d friction / d qd on the diagonal of the KD_N x KD_N row-major D (one state) */
static void add_friction_dqd(const Job *j, const double *qd, double *D)
{
    if (!j->fric) return;
    for (int i = 0; i < KD_N; i++) D[i * KD_N + i] += friction_dqd(j->fr, qd, i);
}


#if KD_W > 1
static void gather(const double *x, kd_v *v)
{
    for (int i = 0; i < KD_N; i++) for (int l = 0; l < KD_W; l++) v[i][l] = x[l * KD_N + i];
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
/* The result of a kernel call: the error naming the first state whose M(q) is not positive
   definite (bad >= 0), else the one output array or a tuple of them; the arrays handed over
   are set to NULL in *out. */
static PyObject *finish(const char *fn, npy_intp bad, int ndim, int nout, PyArrayObject **out)
{
    PyObject *result;
    if (bad >= 0) {
        if (ndim == 1) fail(fn, "q", "M(q) is not positive definite");
        else fail(fn, "q", "M(q) is not positive definite at state %" NPY_INTP_FMT, bad);
        return NULL;
    }
    if (nout == 1) { result = (PyObject *)out[0]; out[0] = NULL; return result; }
    result = PyTuple_New(nout);
    if (result)
        for (int o = 0; o < nout; o++) { PyTuple_SET_ITEM(result, o, (PyObject *)out[o]); out[o] = NULL; }
    return result;
}

#ifdef KD_FLOATING
/* A floating base's configuration q = [p, quaternion (x, y, z, w), joints] (KD_NQ entries per
   state), checked by the quaternion rule and turned into the kernels' z = [g_B, 0, 0, 0, joints]
   (KD_N entries), g_B = R(quaternion)^T g_W: the operations of codegen/algebra.py's rotate_back,
   in its order (the same bits). */
static int get_configuration(const char *fn, const char *arg, PyArrayObject *a, int nd, npy_intp *dims,
                             int *ndim, npy_intp *N, In *in)
{
    npy_intp count = nd == 2 ? dims[0] : 1;
    const double *x = (const double *)PyArray_DATA(a);
    for (npy_intp i = 0; i < count * KD_NQ; i++)
        if (!isfinite(x[i])) {
            Py_DECREF(a);
            if (nd == 1) return fail(fn, arg, "entry %" NPY_INTP_FMT " is not finite", i);
            return fail(fn, arg, "entry [%" NPY_INTP_FMT ", %" NPY_INTP_FMT "] is not finite", i / KD_NQ, i % KD_NQ);
        }
    npy_intp zdims[2] = {count, KD_N};
    PyArrayObject *z = (PyArrayObject *)PyArray_SimpleNew(nd, nd == 2 ? zdims : zdims + 1, NPY_DOUBLE);
    if (z == NULL) { Py_DECREF(a); return -1; }
    double *o = (double *)PyArray_DATA(z);
    const double gx = KD_GX, gy = KD_GY, gz = KD_GZ;
    for (npy_intp s = 0; s < count; s++, x += KD_NQ, o += KD_N) {
        const double qx = x[3], qy = x[4], qz = x[5], qw = x[6];
        const double norm = sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
        if (fabs(norm - 1) > 1e-9) {
            Py_DECREF(a); Py_DECREF(z);
            char where[64] = "";
            if (nd == 2) PyOS_snprintf(where, sizeof where, "row %" NPY_INTP_FMT ": ", s);
            return fail(fn, arg, "%sthe base quaternion (entries 4..7, x y z w) has norm %.12g, not 1 within 1e-09 "
                        "(normalise it first: ConfigurationSpace.normalize)", where, norm);
        }
        const double tx = 2 * (qz * gy - qy * gz), ty = 2 * (qx * gz - qz * gx), tz = 2 * (qy * gx - qx * gy);
        o[0] = gx + qw * tx - (qy * tz - qz * ty);
        o[1] = gy + qw * ty - (qz * tx - qx * tz);
        o[2] = gz + qw * tz - (qx * ty - qy * tx);
        o[3] = o[4] = o[5] = 0.0;
        for (int j = 0; j < KD_N - 6; j++) o[6 + j] = x[7 + j];
    }
    Py_DECREF(a);
    *ndim = nd; *N = count;
    in->arr = z; in->data = (const double *)PyArray_DATA(z);
    return 0;
}
#endif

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
#ifdef KD_FLOATING
    /* the first argument q of a floating base: nq entries (z of nv entries is taken as well) */
    if (arg[0] == 'q' && arg[1] == '\0' && *ndim == 0 && (nd == 1 || nd == 2) && dims[nd - 1] == KD_NQ)
        return get_configuration(fn, arg, a, nd, dims, ndim, N, in);
#endif
    if ((nd != 1 && nd != 2) || dims[nd - 1] != KD_N) {
        char shape[120] = "";
        for (int d = 0; d < nd && d < 6; d++) {
            size_t len = strlen(shape);
            PyOS_snprintf(shape + len, sizeof shape - len, d ? ", %" NPY_INTP_FMT : "%" NPY_INTP_FMT, dims[d]);
        }
        Py_DECREF(a);
        int width = KD_N;
#ifdef KD_FLOATING
        if (arg[0] == 'q' && arg[1] == '\0') width = KD_NQ;      /* what a user passes: q */
#endif
        return fail(fn, arg, "expected shape (%d,) or (N, %d), got (%s%s)", width, width, shape, nd == 1 ? "," : "");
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

/* Match positional and keyword arguments to names[0..nnames-1], "params" (slots[nnames]) and
   "threads" (slots[nnames + 1]); names[nreq..] are optional. */
static int parse(const char *fn, PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames,
                 int nreq, int nnames, const char *const *names, PyObject **slots)
{
    for (int i = 0; i <= nnames + 1; i++) slots[i] = NULL;
    if (nargs > nnames) {
        PyErr_Format(PyExc_TypeError, "%s() takes %d positional arguments but %zd were given", fn, nnames, nargs);
        return -1;
    }
    for (Py_ssize_t i = 0; i < nargs; i++) slots[i] = args[i];
    if (kwnames) {
        Py_ssize_t nk = PyTuple_GET_SIZE(kwnames);
        for (Py_ssize_t i = 0; i < nk; i++) {
            const char *key = PyUnicode_AsUTF8(PyTuple_GET_ITEM(kwnames, i));
            if (key == NULL) return -1;
            int found = -1;
            if (strcmp(key, "params") == 0) found = nnames;
            else if (strcmp(key, "threads") == 0) found = nnames + 1;
            for (int r = 0; r < nnames && found < 0; r++) if (strcmp(key, names[r]) == 0) found = r;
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


static int get_threads(int dflt, const char *fn, PyObject *obj, int *threads);   /* batch.c */

static int kernel_init(Kernel *self, PyObject *args, PyObject *kwds)
{
    PyObject *obj = NULL, *thr = NULL;
    static char *kw[] = {"params", "threads", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "|OO", kw, &obj, &thr)) return -1;
    if (get_threads(0, "Kernel", thr, &self->threads) < 0) return -1;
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

static PyObject *kernel_threads(Kernel *self, void *closure)
{
    (void)closure;
    if (self->threads == 0) Py_RETURN_NONE;
    return PyLong_FromLong(self->threads);
}

static PyGetSetDef kernel_getset[] = {
    {"params", (getter)kernel_params, NULL, "the default parameter values", NULL},
    {"threads", (getter)kernel_threads, NULL, "threads for batches by default (None: every processor)", NULL},
    {NULL, NULL, NULL, NULL, NULL}
};


/* ---- the batch driver (templates/batch.c, after common.c). Every batch method runs through kd_batch:
   the states [0, N) are cut into slices whose boundaries are multiples of KD_W, so that each
   state goes through the same kernel (vector block or scalar tail) as in one thread, and the
   results are bit-for-bit those of one thread; slices run on POSIX threads (the caller holds no
   GIL), each with its own copy of the Job (its own first failing state). */
#if !defined(_WIN32)
#include <pthread.h>
#include <sched.h>
#include <unistd.h>
#define KD_HAVE_THREADS 1
#else
#define KD_HAVE_THREADS 0
#endif

/* least work per thread worth a thread, in the units of KD_COST_<kernel> (kernel_cost in
   c_backend.py: one addition or multiplication; sin, cos count 90): 2*10^6 is about 100 us of
   a Panda batch (0.05 ns per unit), and a second thread costs about as much (measured on the
   idle machine: two threads break even at about 175 us of one thread's work, for MCg, tau and g
   alike; docs/benchmarks.md) */
#ifndef KD_MIN_WORK
#define KD_MIN_WORK 2000000
#endif
#define KD_MAX_THREADS 256

typedef void (*one_fn)(const double *const *, double *const *, const Job *);
typedef void (*qdd_fn)(const double *const *, double *const *, Job *, npy_intp);

/* What one batch method does per state (one, qone) and per KD_W states (blk, qblk); the q-forms
   also get the state's index (they record the first failing state in Job.bad). */
typedef struct {
    int nin, nout;
    npy_intp osize[3];     /* doubles per state of each output */
    double cost;           /* work per state, KD_COST units (threads only for KD_MIN_WORK each) */
    one_fn one, blk;
    qdd_fn qone, qblk;
} Batch;

/* the work of one state of a method (module.c, extra.c: method_costs) */
typedef struct {
    const char *name;
    double cost;
} MethodCost;

typedef struct {
    Job job;
    const Batch *bt;
    npy_intp b0, b1;
} Slice;

static void kd_slice(Slice *s)
{
    const Batch *bt = s->bt;
    Job *job = &s->job;
    const double *ip[3] = {0};
    double *op[3] = {0};
    npy_intp b = s->b0;
#if KD_W > 1
    if (bt->blk || bt->qblk)
        for (; b + KD_W <= s->b1; b += KD_W) {
            for (int i = 0; i < bt->nin; i++) ip[i] = job->in[i] + b * KD_N;
            for (int o = 0; o < bt->nout; o++) op[o] = job->out[o] + b * bt->osize[o];
            if (bt->qblk) bt->qblk(ip, op, job, b); else bt->blk(ip, op, job);
        }
#endif
    for (; b < s->b1; b++) {
        for (int i = 0; i < bt->nin; i++) ip[i] = job->in[i] + b * KD_N;
        for (int o = 0; o < bt->nout; o++) op[o] = job->out[o] + b * bt->osize[o];
        if (bt->qone) bt->qone(ip, op, job, b); else bt->one(ip, op, job);
    }
}

/* processors this process may run on */
static int kd_cpus(void)
{
#if KD_HAVE_THREADS
#if defined(CPU_COUNT) && defined(__linux__)
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0) {
        int c = CPU_COUNT(&set);
        if (c > 0) return c;
    }
#endif
    long c = sysconf(_SC_NPROCESSORS_ONLN);
    return c > 0 ? (int)c : 1;
#else
    return 1;
#endif
}

/* threads for a batch of N states: at most `threads` (0: every processor), and only as many
   as have KD_MIN_WORK of work (bt->cost per state) each */
static int kd_plan(npy_intp N, const Batch *bt, int threads)
{
    double work = bt->cost * (double)N;
    if (threads == 1 || N < 2 * KD_W || work < 2.0 * KD_MIN_WORK) return 1;
    int t = threads > 0 ? threads : kd_cpus();
    double most = work / KD_MIN_WORK;
    npy_intp blocks = N / KD_W;
    if (t > most) t = (int)most;
    if (t > blocks) t = (int)blocks;
    if (t > KD_MAX_THREADS) t = KD_MAX_THREADS;
    return t < 1 ? 1 : t;
}

#if KD_HAVE_THREADS
static void *kd_thread(void *arg)
{
    kd_slice((Slice *)arg);
    return NULL;
}
#endif

/* Run the batch of N states of *job (GIL released by the caller); returns the first failing
   state (Job.bad) or -1. */
static npy_intp kd_batch(const Job *job, npy_intp N, const Batch *bt, int threads)
{
    int T = kd_plan(N, bt, threads);
    if (T <= 1) {
        Slice s = {*job, bt, 0, N};
        kd_slice(&s);
        return s.job.bad;
    }
    Slice s[KD_MAX_THREADS];
    npy_intp blocks = N / KD_W;
    for (int t = 0; t < T; t++) {
        s[t].job = *job;
        s[t].bt = bt;
        s[t].b0 = (blocks * t / T) * KD_W;
        s[t].b1 = t == T - 1 ? N : (blocks * (t + 1) / T) * KD_W;
    }
#if KD_HAVE_THREADS
    pthread_t tid[KD_MAX_THREADS];
    int started[KD_MAX_THREADS] = {0};
    pthread_attr_t attr;
    int have_attr = pthread_attr_init(&attr) == 0;
    if (have_attr) {
        size_t size = 0;
        /* the kernels keep their temporaries on the stack: give each thread at least 16 MB */
        if (pthread_attr_getstacksize(&attr, &size) == 0 && size < ((size_t)16 << 20))
            pthread_attr_setstacksize(&attr, (size_t)16 << 20);
    }
    for (int t = 1; t < T; t++)
        started[t] = pthread_create(&tid[t], have_attr ? &attr : NULL, kd_thread, &s[t]) == 0;
    kd_slice(&s[0]);
    for (int t = 1; t < T; t++) {
        if (started[t]) pthread_join(tid[t], NULL);
        else kd_slice(&s[t]);       /* no thread: run the slice here */
    }
    if (have_attr) pthread_attr_destroy(&attr);
#else
    for (int t = 1; t < T; t++) kd_slice(&s[t]);
#endif
    npy_intp bad = -1;
    for (int t = 0; t < T; t++)
        if (s[t].job.bad >= 0 && (bad < 0 || s[t].job.bad < bad)) bad = s[t].job.bad;
    return bad;
}

/* threads: absent (the kernel's default), None (every processor: 0) or a positive integer */
static int get_threads(int dflt, const char *fn, PyObject *obj, int *threads)
{
    if (obj == NULL) { *threads = dflt; return 0; }
    if (obj == Py_None) { *threads = 0; return 0; }
    long v = -1;
    if (PyLong_Check(obj) && !PyBool_Check(obj)) {
        int overflow = 0;
        v = PyLong_AsLongAndOverflow(obj, &overflow);
        if (overflow > 0) v = KD_MAX_THREADS;      /* more threads than there can be: the most */
        if (v == -1 && PyErr_Occurred()) PyErr_Clear();
    }
    if (v < 1) {
        PyErr_Format(StateError ? StateError : PyExc_ValueError,
                     "%s: threads: expected None (every processor) or a positive integer", fn);
        return -1;
    }
    *threads = v > KD_MAX_THREADS ? KD_MAX_THREADS : (int)v;
    return 0;
}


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
    add_friction(j, in[1], out[0]);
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
    add_friction(j, in[1], bias);
    if (qdd_solve(M, in[2], bias, out[0]) != 0 && j->bad < 0) j->bad = index;
}
static void one_friction(const double *const *in, double *const *out, const Job *j) { friction_one(j->fr, in[0], out[0]); }

#if KD_W > 1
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
    for (int l = 0; l < KD_W; l++) add_friction(j, in[1] + l * KD_N, out[0] + l * KD_N);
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
        add_friction(j, in[1] + l * KD_N, b + l * KD_N);
        if (qdd_solve(Ms + l * KD_N * KD_N, in[2] + l * KD_N, b + l * KD_N, out[0] + l * KD_N) != 0 && j->bad < 0)
            j->bad = index + l;
    }
}
#endif

/* Evaluate a method: nin state arguments, nout outputs of the given sizes (per state); cost is
   the work of one state (KD_COST units, for the batch's threads). */
static PyObject *run(Kernel *self, const char *fn, PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames,
                     int nin, const char *const *names, int nout, const int *osize, const int *ondim, const npy_intp (*oshape)[2],
                     one_fn one, one_fn blk, qdd_fn qone, qdd_fn qblk, double cost)
{
    PyObject *slots[5];
    In in[3] = {{0}};
    PyArrayObject *out[3] = {0};
    double pbuf[KD_NPA], frbuf[KD_NFR];
    Job job;
    int ndim = 0, threads = 1;
    npy_intp N = 0;
    PyObject *result = NULL;
    if (parse(fn, args, nargs, kwnames, nin, nin, names, slots) < 0) return NULL;
    if (get_threads(self->threads, fn, slots[nin + 1], &threads) < 0) return NULL;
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
        Batch bt = {nin, nout, {0, 0, 0}, cost, one, blk, qone, qblk};
        for (int o = 0; o < nout; o++) bt.osize[o] = osize[o];
        Py_BEGIN_ALLOW_THREADS
        job.bad = kd_batch(&job, N, &bt, threads);
        Py_END_ALLOW_THREADS
    }
    result = finish(fn, job.bad, ndim, nout, out);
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

/* work of one state of each method, KD_COST units (batch.c: threads only for KD_MIN_WORK each) */
#define COST_M (KD_COST_kin + KD_COST_M)
#define COST_g (KD_COST_g)
#define COST_C (KD_COST_kin + KD_COST_C)
#define COST_MCg (KD_COST_kin + KD_COST_M + KD_COST_C + KD_COST_gk)
#define COST_tau (KD_COST_kin + KD_COST_tau + KD_COST_friction)
#define COST_qdd (KD_COST_kin + KD_COST_M + KD_COST_tau + KD_COST_friction + KD_N * KD_N * KD_N)
#define COST_Mdot (KD_COST_kin + KD_COST_C)
#define COST_dM_dq (KD_COST_kin + KD_N * KD_COST_C)
#define COST_friction (KD_COST_friction + 4 * KD_N)
static const MethodCost method_costs[] = {{"M", COST_M}, {"g", COST_g}, {"C", COST_C}, {"MCg", COST_MCg}, {"tau", COST_tau}, {"qdd", COST_qdd}, {"Mdot", COST_Mdot}, {"dM_dq", COST_dM_dq}, {"friction", COST_friction}, {NULL, 0}};

static PyObject *m_M(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {NN}, nd[1] = {2}; return run((Kernel *)s, "M", a, n, k, 1, A_q, 1, sz, nd, S_nn, one_M, BLK(blk_M), NULL, NULL, COST_M); }
static PyObject *m_g(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {N1}, nd[1] = {1}; return run((Kernel *)s, "g", a, n, k, 1, A_q, 1, sz, nd, S_n, one_g, BLK(blk_g), NULL, NULL, COST_g); }
static PyObject *m_C(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {NN}, nd[1] = {2}; return run((Kernel *)s, "C", a, n, k, 2, A_qqd, 1, sz, nd, S_nn, one_C, BLK(blk_C), NULL, NULL, COST_C); }
static PyObject *m_MCg(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[3] = {NN, NN, N1}, nd[3] = {2, 2, 1}; return run((Kernel *)s, "MCg", a, n, k, 2, A_qqd, 3, sz, nd, S_mcg, one_MCg, BLK(blk_MCg), NULL, NULL, COST_MCg); }
static PyObject *m_tau(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {N1}, nd[1] = {1}; return run((Kernel *)s, "tau", a, n, k, 3, A_qqdqdd, 1, sz, nd, S_n, one_tau, BLK(blk_tau), NULL, NULL, COST_tau); }
static PyObject *m_qdd(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {N1}, nd[1] = {1}; return run((Kernel *)s, "qdd", a, n, k, 3, A_qqdtau, 1, sz, nd, S_n, NULL, NULL, one_qdd, BLK(blk_qdd), COST_qdd); }
static PyObject *m_Mdot(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {NN}, nd[1] = {2}; return run((Kernel *)s, "Mdot", a, n, k, 2, A_qqd, 1, sz, nd, S_nn, one_Mdot, NULL, NULL, NULL, COST_Mdot); }
static PyObject *m_dM(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {NNN}, nd[1] = {2}; return run((Kernel *)s, "dM_dq", a, n, k, 1, A_q, 1, sz, nd, S_dm, one_dM, NULL, NULL, NULL, COST_dM_dq); }
static PyObject *m_friction(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ int sz[1] = {N1}, nd[1] = {1}; return run((Kernel *)s, "friction", a, n, k, 1, A_qd, 1, sz, nd, S_n, one_friction, NULL, NULL, NULL, COST_friction); }

static PyMethodDef kernel_methods[] = {
    {"M", (PyCFunction)(void (*)(void))m_M, METH_FASTCALL | METH_KEYWORDS, "M($self, q, \052, params=None)\012--\012\012Inertia matrix M(q), eq. (28) (with the rotor inertias G\302\262Jm on the diagonal).\012\012Parameters\012----------\012q : array_like, shape (n,) or (N, n)\012params : array_like, shape (m,), optional, keyword-only\012    Runtime parameters named in \140\140free\140\140 (default :attr:\140params\140).\012\012Returns\012-------\012ndarray, shape (n, n) or (N, n, n)"},
    {"C", (PyCFunction)(void (*)(void))m_C, METH_FASTCALL | METH_KEYWORDS, "C($self, q, qd, \052, params=None)\012--\012\012Coriolis/centrifugal matrix C(q, q\314\207), eq. (52) (\341\271\200 \342\210\222 2C skew-symmetric).\012\012Parameters\012----------\012q, qd : array_like, shape (n,) or (N, n)\012params : array_like, shape (m,), optional, keyword-only\012    Runtime parameters named in \140\140free\140\140 (default :attr:\140params\140).\012\012Returns\012-------\012ndarray, shape (n, n) or (N, n, n)"},
    {"g", (PyCFunction)(void (*)(void))m_g, METH_FASTCALL | METH_KEYWORDS, "g($self, q, \052, params=None)\012--\012\012Gravity vector g(q), eq. (45).\012\012Parameters\012----------\012q : array_like, shape (n,) or (N, n)\012params : array_like, shape (m,), optional, keyword-only\012    Runtime parameters named in \140\140free\140\140 (default :attr:\140params\140).\012\012Returns\012-------\012ndarray, shape (n,) or (N, n)"},
    {"MCg", (PyCFunction)(void (*)(void))m_MCg, METH_FASTCALL | METH_KEYWORDS, "MCg($self, q, qd, \052, params=None)\012--\012\012(M, C, g) from one call (one kinematic pass).\012\012Parameters\012----------\012q, qd : array_like, shape (n,) or (N, n)\012params : array_like, shape (m,), optional, keyword-only\012    Runtime parameters named in \140\140free\140\140 (default :attr:\140params\140).\012\012Returns\012-------\012tuple of ndarray\012    M (n, n), C (n, n), g (n,); with a leading axis N for a batch."},
    {"tau", (PyCFunction)(void (*)(void))m_tau, METH_FASTCALL | METH_KEYWORDS, "tau($self, q, qd, qdd, \052, params=None)\012--\012\012Inverse dynamics \317\204 = M q\314\210 + C q\314\207 + g (+ friction, eq. 46, with actuators).\012\012Parameters\012----------\012q, qd, qdd : array_like, shape (n,) or (N, n)\012params : array_like, shape (m,), optional, keyword-only\012    Runtime parameters named in \140\140free\140\140 (default :attr:\140params\140).\012\012Returns\012-------\012ndarray, shape (n,) or (N, n)"},
    {"qdd", (PyCFunction)(void (*)(void))m_qdd, METH_FASTCALL | METH_KEYWORDS, "qdd($self, q, qd, tau, \052, params=None)\012--\012\012Forward dynamics: q\314\210 solving M q\314\210 = \317\204 \342\210\222 C q\314\207 \342\210\222 g \342\210\222 \317\204_f (Cholesky; no inverse).\012\012Parameters\012----------\012q, qd, tau : array_like, shape (n,) or (N, n)\012params : array_like, shape (m,), optional, keyword-only\012    Runtime parameters named in \140\140free\140\140 (default :attr:\140params\140).\012\012Returns\012-------\012ndarray, shape (n,) or (N, n)\012\012Raises\012------\012StateError\012    M(q) is not positive definite."},
    {"Mdot", (PyCFunction)(void (*)(void))m_Mdot, METH_FASTCALL | METH_KEYWORDS, "Mdot($self, q, qd, \052, params=None)\012--\012\012\341\271\200(q, q\314\207) = C + C\341\265\200 (eq. 55).\012\012Parameters\012----------\012q, qd : array_like, shape (n,) or (N, n)\012params : array_like, shape (m,), optional, keyword-only\012    Runtime parameters named in \140\140free\140\140 (default :attr:\140params\140).\012\012Returns\012-------\012ndarray, shape (n, n) or (N, n, n)"},
    {"dM_dq", (PyCFunction)(void (*)(void))m_dM, METH_FASTCALL | METH_KEYWORDS, "dM_dq($self, q, \052, params=None)\012--\012\012\342\210\202M/\342\210\202q in the layout of Definition 2: column j n + k holds \342\210\202M[:, j]/\342\210\202q_k.\012\012Parameters\012----------\012q : array_like, shape (n,) or (N, n)\012params : array_like, shape (m,), optional, keyword-only\012    Runtime parameters named in \140\140free\140\140 (default :attr:\140params\140).\012\012Returns\012-------\012ndarray, shape (n, n\302\262) or (N, n, n\302\262)"},
    {"friction", (PyCFunction)(void (*)(void))m_friction, METH_FASTCALL | METH_KEYWORDS, "friction($self, qd, \052, params=None)\012--\012\012Joint friction G\302\262B q\314\207 + |G|Tc\302\261 (Tc+ for q\314\207 > 0, Tc\342\210\222 for q\314\207 < 0, 0 at rest), plus the\012sigmoid where an actuator has one (:class:\140krondyn.robot.Actuator\140).\012\012Parameters\012----------\012qd : array_like, shape (n,) or (N, n)\012params : array_like, shape (m,), optional, keyword-only\012    Runtime parameters named in \140\140free\140\140 (default :attr:\140params\140).\012\012Returns\012-------\012ndarray, shape (n,) or (N, n)\012    Zero without actuators."},
    {NULL, NULL, 0, NULL}
};


static void kernel_dealloc(Kernel *self)
{
    Py_CLEAR(self->front);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "_kd_bitwise.Kernel",
    .tp_basicsize = sizeof(Kernel),
    .tp_dealloc = (destructor)kernel_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Compiled kernels of one robot (krondyn); see krondyn.codegen.NumericModel.",
    .tp_methods = kernel_methods,
    .tp_getset = kernel_getset,
    .tp_init = (initproc)kernel_init,
    .tp_new = PyType_GenericNew,
};

/* plan(method, N, threads): the threads a batch of N states of *method* runs on (threads: 0 for
   every processor), as kd_batch decides it; for tests and benchmarks */
static PyObject *m_plan(PyObject *self, PyObject *args)
{
    const char *name;
    Py_ssize_t N;
    int threads;
    (void)self;
    if (!PyArg_ParseTuple(args, "sni", &name, &N, &threads)) return NULL;
    if (threads < 0) {
        PyErr_SetString(PyExc_ValueError, "plan: threads: expected 0 (every processor) or a positive integer");
        return NULL;
    }
    for (int i = 0; method_costs[i].name != NULL; i++)
        if (strcmp(method_costs[i].name, name) == 0) {
            Batch bt = {0};
            bt.cost = method_costs[i].cost;
            return PyLong_FromLong(kd_plan(N, &bt, threads));
        }
    PyErr_Format(PyExc_KeyError, "%s", name);
    return NULL;
}

static PyMethodDef module_methods[] = {
    {"plan", m_plan, METH_VARARGS, "plan(method, N, threads): threads for a batch of N states (threads 0: every processor)"},
    {NULL, NULL, 0, NULL}
};

static struct PyModuleDef moduledef = {PyModuleDef_HEAD_INIT, "_kd_bitwise", "krondyn generated kernels", -1,
                                       module_methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__kd_bitwise(void)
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
    PyModule_AddIntConstant(m, "min_work", KD_MIN_WORK);
    PyObject *costs = PyDict_New();
    for (int i = 0; costs != NULL && method_costs[i].name != NULL; i++) {
        PyObject *v = PyFloat_FromDouble(method_costs[i].cost);
        if (v == NULL || PyDict_SetItemString(costs, method_costs[i].name, v) < 0) Py_CLEAR(costs);
        Py_XDECREF(v);
    }
    if (costs == NULL || PyModule_AddObject(m, "costs", costs) < 0) { Py_XDECREF(costs); Py_DECREF(m); return NULL; }
    return m;
}
