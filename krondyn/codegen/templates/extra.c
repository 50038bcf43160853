/* ---- task space and derivatives (the module built on first use; see codegen/taskspace.py,
   codegen/derivatives.py: rnea_derivatives). Frames 1..KD_N are the links, KD_N + 1 the tool,
   KD_N + 2 .. KD_NF the named frames (Robot.frames, in order). */
#define KD_NF @NF@
#define KD_FK (12 * KD_NF + 6 * KD_N)
#define KD_FKD (12 * KD_NF + 12 * KD_N)
static const int revolute[KD_N] = {@REVOLUTE@};
/* support[f - 1][j]: whether joint j moves frame f (its Jacobian's non-zero columns; on a chain j < f) */
static const unsigned char support[KD_NF][KD_N] = {@SUPPORT@};
/* the names the link argument takes besides "tool": the named frames first (a frame's name wins
   over a link's, as in the Python front), then the links; {NULL, 0} ends it */
static const struct { const char *name; Py_ssize_t size; int frame; } frame_names[] = {@FRAME_NAMES@};

static void frame44(const double *f, double *T)
{
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) T[4 * r + c] = f[3 * r + c];
        T[4 * r + 3] = f[9 + r];
    }
    T[12] = 0.0; T[13] = 0.0; T[14] = 0.0; T[15] = 1.0;
}

static void cross3(const double *a, const double *b, double *c)
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

/* The 6 x n Jacobian (row-major, rows [linear; angular]) of the origin of frame `link`
   from the output of kd_fk / kd_fkd. */
static void jac_from(const double *buf, int link, double *J)
{
    const double *p = buf + 12 * (link - 1) + 9, *z = buf + 12 * KD_NF, *o = z + 3 * KD_N;
    int last = link > KD_N ? KD_N : link;
    memset(J, 0, 6 * KD_N * sizeof(double));
    for (int j = 0; j < last; j++) {
        if (!support[link - 1][j]) continue;
        const double *zj = z + 3 * j;
        if (revolute[j]) {
            double r[3] = {p[0] - o[3 * j], p[1] - o[3 * j + 1], p[2] - o[3 * j + 2]}, c[3];
            cross3(zj, r, c);
            for (int a = 0; a < 3; a++) { J[a * KD_N + j] = c[a]; J[(3 + a) * KD_N + j] = zj[a]; }
        } else {
            for (int a = 0; a < 3; a++) J[a * KD_N + j] = zj[a];
        }
    }
}

static void one_fk(const double *const *in, double *const *out, const Job *j)
{
    double buf[KD_FK];
    kd_fk(in[0], j->p, buf);
    if (j->link == 0)
        for (int i = 0; i < KD_N; i++) frame44(buf + 12 * i, out[0] + 16 * i);
    else
        frame44(buf + 12 * (j->link - 1), out[0]);
}

static void one_jac(const double *const *in, double *const *out, const Job *j)
{
    double buf[KD_FK];
    kd_fk(in[0], j->p, buf);
    jac_from(buf, j->link, out[0]);
}

/* the Jacobians of every frame 1..KD_NF (links, the tool, the named frames) from one kinematic pass */
static void one_jall(const double *const *in, double *const *out, const Job *j)
{
    double buf[KD_FK];
    kd_fk(in[0], j->p, buf);
    for (int f = 1; f <= KD_NF; f++) jac_from(buf, f, out[0] + 6 * KD_N * (f - 1));
}

static void one_jdot(const double *const *in, double *const *out, const Job *j)
{
    double buf[KD_FKD], J[6 * KD_N], pd[3] = {0, 0, 0};
    const double *qd = in[1];
    kd_fkd(in[0], qd, j->p, buf);
    jac_from(buf, j->link, J);
    for (int a = 0; a < 3; a++)
        for (int k = 0; k < KD_N; k++) pd[a] += J[a * KD_N + k] * qd[k];
    const double *p = buf + 12 * (j->link - 1) + 9, *z = buf + 12 * KD_NF, *o = z + 3 * KD_N;
    const double *zd = o + 3 * KD_N, *od = zd + 3 * KD_N;
    int last = j->link > KD_N ? KD_N : j->link;
    double *r = out[0];
    for (int a = 0; a < 6; a++) r[a] = 0.0;
    for (int k = 0; k < last; k++) {
        if (!support[j->link - 1][k]) continue;
        const double *zk = z + 3 * k, *zdk = zd + 3 * k;
        if (revolute[k]) {
            double d[3] = {p[0] - o[3 * k], p[1] - o[3 * k + 1], p[2] - o[3 * k + 2]};
            double dd[3] = {pd[0] - od[3 * k], pd[1] - od[3 * k + 1], pd[2] - od[3 * k + 2]}, c1[3], c2[3];
            cross3(zdk, d, c1);
            cross3(zk, dd, c2);
            for (int a = 0; a < 3; a++) { r[a] += (c1[a] + c2[a]) * qd[k]; r[3 + a] += zdk[a] * qd[k]; }
        } else {
            for (int a = 0; a < 3; a++) r[a] += zdk[a] * qd[k];
        }
    }
}

/* dtau_dq, dtau_dqd (+ the friction's derivative on dtau_dqd's diagonal, friction_dqd) */
static void dtau_one(const double *k, const double *qd, const double *qdd, const Job *j, double *dq, double *dqd)
{
    double buf[2 * KD_N * KD_N];
    kd_dtau(k, qd, qdd, j->p, buf);
    memcpy(dq, buf, KD_N * KD_N * sizeof(double));
    memcpy(dqd, buf + KD_N * KD_N, KD_N * KD_N * sizeof(double));
    add_friction_dqd(j, qd, dqd);
}

static void one_dtau(const double *const *in, double *const *out, const Job *j)
{
    double k[KD_NKA];
    kd_kin(in[0], j->p, k);
    dtau_one(k, in[1], in[2], j, out[0], out[1]);
}

#if KD_W > 1
static void blk_dtau(const double *const *in, double *const *out, const Job *j)
{
    kd_v q[KD_N], qd[KD_N], qdd[KD_N], k[KD_NKA], d[2 * KD_N * KD_N];
    gather(in[0], q); gather(in[1], qd); gather(in[2], qdd);
    kv_kin(q, j->p, k);
    kv_dtau(k, qd, qdd, j->p, d);
    for (int l = 0; l < KD_W; l++) {
        double *a = out[0] + l * KD_N * KD_N, *b = out[1] + l * KD_N * KD_N;
        for (int i = 0; i < KD_N * KD_N; i++) { a[i] = d[i][l]; b[i] = d[KD_N * KD_N + i][l]; }
        add_friction_dqd(j, in[1] + l * KD_N, b);
    }
}
#endif

/* chol_factor, chol_apply: common.c */

/* X = (L L^T)^-1 B for B of shape (KD_N, 3 KD_N), row-major, in place: the columns side by side,
   so that the inner loops run over them. */
static void chol_apply3(const double *L, double *B)
{
    enum { W = 3 * KD_N };
    double inv[KD_N];
    for (int i = 0; i < KD_N; i++) inv[i] = 1.0 / L[i * KD_N + i];
    for (int i = 0; i < KD_N; i++) {            /* L Y = B */
        double *bi = B + i * W;
        for (int k = 0; k < i; k++) {
            const double l = L[i * KD_N + k], *bk = B + k * W;
            for (int c = 0; c < W; c++) bi[c] -= l * bk[c];
        }
        for (int c = 0; c < W; c++) bi[c] *= inv[i];
    }
    for (int i = KD_N - 1; i >= 0; i--) {       /* L^T X = Y */
        double *bi = B + i * W;
        for (int k = i + 1; k < KD_N; k++) {
            const double l = L[k * KD_N + i], *bk = B + k * W;
            for (int c = 0; c < W; c++) bi[c] -= l * bk[c];
        }
        for (int c = 0; c < W; c++) bi[c] *= inv[i];
    }
}

/* dqdd/dq = -M^-1 dtau/dq, dqdd/dqd = -M^-1 dtau/dqd at (q, qd, qdd(q, qd, tau)), dqdd/dtau = M^-1;
   by solves with the Cholesky factor of M (the three right-hand sides side by side). */
static void one_dqdd(const double *const *in, double *const *out, Job *j, npy_intp index)
{
    double k[KD_NKA], mu[KD_NU], L[KD_N * KD_N], bias[KD_N], zero[KD_N], qdd[KD_N];
    double dq[KD_N * KD_N], dqd[KD_N * KD_N], B[3 * KD_N * KD_N];
    memset(zero, 0, sizeof zero);
    kd_kin(in[0], j->p, k); kd_M(k, j->p, mu); sym_full(mu, L);
    kd_tau(k, in[1], zero, j->p, bias);
    add_friction(j, in[1], bias);
    if (chol_factor(L) != 0) {
        if (j->bad < 0) j->bad = index;
        for (int o = 0; o < 3; o++) for (int i = 0; i < KD_N * KD_N; i++) out[o][i] = NAN;
        return;
    }
    for (int i = 0; i < KD_N; i++) qdd[i] = in[2][i] - bias[i];
    chol_apply(L, qdd, 1, qdd, 1);
    dtau_one(k, in[1], qdd, j, dq, dqd);
    for (int i = 0; i < KD_N; i++)
        for (int c = 0; c < KD_N; c++) {
            B[i * 3 * KD_N + c] = -dq[i * KD_N + c];
            B[i * 3 * KD_N + KD_N + c] = -dqd[i * KD_N + c];
            B[i * 3 * KD_N + 2 * KD_N + c] = (double)(i == c);
        }
    chol_apply3(L, B);
    for (int i = 0; i < KD_N; i++)
        for (int c = 0; c < KD_N; c++) {
            out[0][i * KD_N + c] = B[i * 3 * KD_N + c];
            out[1][i * KD_N + c] = B[i * 3 * KD_N + KD_N + c];
            out[2][i * KD_N + c] = B[i * 3 * KD_N + 2 * KD_N + c];
        }
}

/* link: None (dflt), an integer 1..KD_N, "tool" (KD_N + 1), or the name of a link or a named frame
   (frame_names); another name: 1 (the Python front gives the message, when the kernel has one) */
static int get_link(const char *fn, PyObject *obj, int dflt, int *link, int front)
{
    if (obj == NULL || obj == Py_None) { *link = dflt; return 0; }
    if (PyUnicode_Check(obj)) {
        Py_ssize_t size = 0;
        const char *s = PyUnicode_AsUTF8AndSize(obj, &size);
        if (s == NULL) { PyErr_Clear(); s = "?"; size = 1; }
        if (size == 4 && memcmp(s, "tool", 4) == 0) { *link = KD_N + 1; return 0; }
        for (int i = 0; frame_names[i].name != NULL; i++)
            if (frame_names[i].size == size && memcmp(frame_names[i].name, s, (size_t)size) == 0) {
                *link = frame_names[i].frame;
                return 0;
            }
        if (front) return 1;
        return fail(fn, "link", "no frame '%.60s': expected an integer 1..%d or 'tool'", s, KD_N);
    }
    if (PyBool_Check(obj) || PyFloat_Check(obj))
        return fail(fn, "link", "expected an integer 1..%d or 'tool'", KD_N);
    PyObject *idx = PyNumber_Index(obj);
    if (idx == NULL) { PyErr_Clear(); return fail(fn, "link", "expected an integer 1..%d or 'tool'", KD_N); }
    long v = PyLong_AsLong(idx);
    Py_DECREF(idx);
    if (v == -1 && PyErr_Occurred()) { PyErr_Clear(); v = 0; }
    if (v < 1 || v > KD_N) return fail(fn, "link", "%ld is out of range: expected 1..%d or 'tool'", v, KD_N);
    *link = (int)v;
    return 0;
}

/* a named frame: the call as it came, to the Python front, front(fn, args, kwargs) */
static PyObject *delegate(Kernel *self, const char *fn, PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames)
{
    Py_ssize_t nk = kwnames ? PyTuple_GET_SIZE(kwnames) : 0;
    PyObject *a = PyTuple_New(nargs), *k = PyDict_New(), *r = NULL;
    if (a == NULL || k == NULL) goto out;
    for (Py_ssize_t i = 0; i < nargs; i++) { Py_INCREF(args[i]); PyTuple_SET_ITEM(a, i, args[i]); }
    for (Py_ssize_t i = 0; i < nk; i++)
        if (PyDict_SetItem(k, PyTuple_GET_ITEM(kwnames, i), args[nargs + i]) < 0) goto out;
    r = PyObject_CallFunction(self->front, "sOO", fn, a, k);
out:
    Py_XDECREF(a);
    Py_XDECREF(k);
    return r;
}

/* _set_front(f): f(fn, args, kwargs) evaluates a call whose link is a name other than "tool" */
static PyObject *m_set_front(PyObject *s, PyObject *f)
{
    Kernel *self = (Kernel *)s;
    Py_XSETREF(self->front, f == Py_None ? NULL : (Py_INCREF(f), f));
    Py_RETURN_NONE;
}

typedef void (*x_fn)(const double *const *, double *const *, Job *, npy_intp);
typedef void (*xb_fn)(const double *const *, double *const *, const Job *);

/* Evaluate: nin states (names[0..nin-1]), an optional link (names[nin], if has_link), nout outputs
   each of per-state shape oshape[o][0..ondim[o]-1]. */
static PyObject *run_x(Kernel *self, const char *fn, PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames,
                       int nin, int has_link, int dflt_link, const char *const *names,
                       int nout, int ondim_all, int ondim_one, npy_intp d0, npy_intp d1, npy_intp d2,
                       x_fn one, xb_fn blk, double cost)
{
    PyObject *slots[6];
    In in[3] = {{0}};
    PyArrayObject *out[3] = {0};
    double pbuf[KD_NPA], frbuf[KD_NFR];
    Job job;
    int ndim = 0, link = 0, threads = 1;
    npy_intp N = 0;
    PyObject *result = NULL;
    int nn = nin + (has_link ? 1 : 0);
    if (parse(fn, args, nargs, kwnames, nin, nn, names, slots) < 0) return NULL;
    if (get_threads(self->threads, fn, slots[nn + 1], &threads) < 0) return NULL;
    for (int i = 0; i < nin; i++)
        if (get_state(fn, names[i], slots[i], &ndim, &N, &in[i]) < 0) goto done;
    if (has_link) {
        int r = get_link(fn, slots[nin], dflt_link, &link, self->front != NULL);
        if (r < 0) goto done;
        if (r == 1) { result = delegate(self, fn, args, nargs, kwnames); goto done; }
    }
    if (get_params(self, fn, slots[nn], pbuf, frbuf, &job) < 0) goto done;
    job.bad = -1;
    job.link = link;
    /* per-state shape: (d0, d1, d2) truncated to ondim (fk of all frames: (n, 4, 4); one frame: (4, 4)) */
    int od = (has_link && link != 0) ? ondim_one : ondim_all;
    npy_intp shape[3] = {d0, d1, d2};
    const npy_intp *sh = (od == ondim_all) ? shape : shape + (ondim_all - ondim_one);
    npy_intp osize = 1;
    for (int d = 0; d < od; d++) osize *= sh[d];
    for (int o = 0; o < nout; o++) {
        npy_intp dims[4];
        int nd = 0;
        if (ndim == 2) dims[nd++] = N;
        for (int d = 0; d < od; d++) dims[nd++] = sh[d];
        out[o] = (PyArrayObject *)PyArray_SimpleNew(nd, dims, NPY_DOUBLE);
        if (out[o] == NULL) goto done;
    }
    for (int i = 0; i < nin; i++) job.in[i] = in[i].data;
    for (int o = 0; o < nout; o++) job.out[o] = (double *)PyArray_DATA(out[o]);
    if (ndim == 1) one(job.in, job.out, &job, 0);
    else {
        Batch bt = {nin, nout, {osize, osize, osize}, cost, NULL, blk, one, NULL};
        Py_BEGIN_ALLOW_THREADS
        job.bad = kd_batch(&job, N, &bt, threads);
        Py_END_ALLOW_THREADS
    }
    result = finish(fn, job.bad, ndim, nout, out);
done:
    for (int i = 0; i < 3; i++) { Py_XDECREF(in[i].arr); Py_XDECREF(out[i]); }
    return result;
}

static void x_fk(const double *const *in, double *const *out, Job *j, npy_intp b) { (void)b; one_fk(in, out, j); }
static void x_jac(const double *const *in, double *const *out, Job *j, npy_intp b) { (void)b; one_jac(in, out, j); }
static void x_jall(const double *const *in, double *const *out, Job *j, npy_intp b) { (void)b; one_jall(in, out, j); }
static void x_jdot(const double *const *in, double *const *out, Job *j, npy_intp b) { (void)b; one_jdot(in, out, j); }
static void x_dtau(const double *const *in, double *const *out, Job *j, npy_intp b) { (void)b; one_dtau(in, out, j); }

#if KD_W > 1
#define XBLK(x) x
#else
#define XBLK(x) NULL
#endif
static const char *const X_ql[] = {"q", "link"}, *const X_qqdl[] = {"q", "qd", "link"},
                  *const X_qqdqdd[] = {"q", "qd", "qdd"}, *const X_qqdtau[] = {"q", "qd", "tau"};

/* work of one state of each method, KD_COST units (batch.c: threads only for KD_MIN_WORK each) */
#define COST_fk (KD_COST_fk + 16 * KD_N)
#define COST_jacobian (KD_COST_fk + 12 * KD_N)
#define COST_jacobian_dot_qd (KD_COST_fkd + 40 * KD_N)
#define COST_jacobian_all (KD_COST_fk + 12 * KD_N * KD_NF)
#define COST_tau_derivatives (KD_COST_kin + KD_COST_dtau)
#define COST_qdd_derivatives (KD_COST_kin + KD_COST_M + KD_COST_tau + KD_COST_dtau + 3 * KD_N * KD_N * KD_N)
static const MethodCost method_costs[] = {{"fk", COST_fk}, {"jacobian", COST_jacobian}, {"jacobian_dot_qd", COST_jacobian_dot_qd}, {"jacobian_all", COST_jacobian_all}, {"tau_derivatives", COST_tau_derivatives}, {"qdd_derivatives", COST_qdd_derivatives}, {NULL, 0}};

static PyObject *m_fk(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ return run_x((Kernel *)s, "fk", a, n, k, 1, 1, 0, X_ql, 1, 3, 2, KD_N, 4, 4, x_fk, NULL, COST_fk); }
static PyObject *m_jacobian(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ return run_x((Kernel *)s, "jacobian", a, n, k, 1, 1, KD_N + 1, X_ql, 1, 2, 2, 6, KD_N, 0, x_jac, NULL, COST_jacobian); }
static PyObject *m_jall(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ return run_x((Kernel *)s, "jacobians", a, n, k, 1, 0, 0, X_ql, 1, 3, 3, KD_NF, 6, KD_N, x_jall, NULL, COST_jacobian_all); }
static PyObject *m_jdot(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ return run_x((Kernel *)s, "jacobian_dot_qd", a, n, k, 2, 1, KD_N + 1, X_qqdl, 1, 1, 1, 6, 0, 0, x_jdot, NULL, COST_jacobian_dot_qd); }
static PyObject *m_dtau(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ return run_x((Kernel *)s, "tau_derivatives", a, n, k, 3, 0, 0, X_qqdqdd, 2, 2, 2, KD_N, KD_N, 0, x_dtau, XBLK(blk_dtau), COST_tau_derivatives); }
static PyObject *m_dqdd(PyObject *s, PyObject *const *a, Py_ssize_t n, PyObject *k)
{ return run_x((Kernel *)s, "qdd_derivatives", a, n, k, 3, 0, 0, X_qqdtau, 3, 2, 2, KD_N, KD_N, 0, one_dqdd, NULL, COST_qdd_derivatives); }

static PyMethodDef kernel_methods[] = {
    {"fk", (PyCFunction)(void (*)(void))m_fk, METH_FASTCALL | METH_KEYWORDS, @DOC:fk@},
    {"jacobian", (PyCFunction)(void (*)(void))m_jacobian, METH_FASTCALL | METH_KEYWORDS, @DOC:jacobian@},
    {"jacobian_dot_qd", (PyCFunction)(void (*)(void))m_jdot, METH_FASTCALL | METH_KEYWORDS, @DOC:jacobian_dot_qd@},
    {"tau_derivatives", (PyCFunction)(void (*)(void))m_dtau, METH_FASTCALL | METH_KEYWORDS, @DOC:tau_derivatives@},
    {"qdd_derivatives", (PyCFunction)(void (*)(void))m_dqdd, METH_FASTCALL | METH_KEYWORDS, @DOC:qdd_derivatives@},
    {"jacobian_all", (PyCFunction)(void (*)(void))m_jall, METH_FASTCALL | METH_KEYWORDS,
     "jacobian_all(q, *, params=None, threads=None)\n--\n\nThe Jacobians (frames, 6, n) of the link frames 1..n, the tool frame and the named frames from one kinematic pass (CompiledModel.jacobians)."},
    {"_set_front", m_set_front, METH_O, "_set_front(f): the Python front of named frames (f(fn, args, kwargs))"},
    {NULL, NULL, 0, NULL}
};
