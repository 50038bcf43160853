/* krondyn @VERSION@: Python extension module for @ROBOT@; generated, do not edit. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <string.h>
#include "kd.h"

static PyObject *StateError = NULL;
static const char *const param_names[KD_NPA] = {@PARAM_NAMES@};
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
static inline void chol_apply(const double *L, const double *b, int bs, double *x, int xs)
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
static inline void add_friction(const Job *j, const double *qd, double *out)
{
    if (!j->fric) return;
    double f[KD_N];
    friction_one(j->fr, qd, f);
    for (int i = 0; i < KD_N; i++) out[i] += f[i];
}

/* D += d friction / d qd on the diagonal of the KD_N x KD_N row-major D (one state) */
static inline void add_friction_dqd(const Job *j, const double *qd, double *D)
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

