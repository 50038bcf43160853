/* krondyn @VERSION@: Python extension module for @ROBOT@; generated, do not edit. */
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
    int threads;             /* threads for batches: 0 = every processor */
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

#include "kd_batch.h"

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

/* Match positional and keyword arguments to names[0..nreq-1], "params" (slots[nreq]) and
   "threads" (slots[nreq + 1]). */
static int parse(const char *fn, PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames,
                 int nreq, const char *const *names, PyObject **slots)
{
    for (int i = 0; i <= nreq + 1; i++) slots[i] = NULL;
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
            else if (strcmp(key, "threads") == 0) found = nreq + 1;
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

/* Evaluate a method: nin state arguments, nout outputs of the given sizes (per state). */
static PyObject *run(Kernel *self, const char *fn, PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames,
                     int nin, const char *const *names, int nout, const int *osize, const int *ondim, const npy_intp (*oshape)[2],
                     one_fn one, one_fn blk, qdd_fn qone, qdd_fn qblk)
{
    PyObject *slots[5];
    In in[3] = {{0}};
    PyArrayObject *out[3] = {0};
    double pbuf[KD_NPA], frbuf[3 * KD_N];
    Job job;
    int ndim = 0, threads = 1;
    npy_intp N = 0;
    PyObject *result = NULL;
    if (parse(fn, args, nargs, kwnames, nin, names, slots) < 0) return NULL;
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
        Batch bt = {nin, nout, {0, 0, 0}, one, blk, qone, qblk};
        for (int o = 0; o < nout; o++) bt.osize[o] = osize[o];
        Py_BEGIN_ALLOW_THREADS
        job.bad = kd_batch(&job, N, &bt, threads);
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
    PyModule_AddIntConstant(m, "min_work", KD_MIN_WORK);
    return m;
}
