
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
    {"M", (PyCFunction)(void (*)(void))m_M, METH_FASTCALL | METH_KEYWORDS, @DOC:M@},
    {"C", (PyCFunction)(void (*)(void))m_C, METH_FASTCALL | METH_KEYWORDS, @DOC:C@},
    {"g", (PyCFunction)(void (*)(void))m_g, METH_FASTCALL | METH_KEYWORDS, @DOC:g@},
    {"MCg", (PyCFunction)(void (*)(void))m_MCg, METH_FASTCALL | METH_KEYWORDS, @DOC:MCg@},
    {"tau", (PyCFunction)(void (*)(void))m_tau, METH_FASTCALL | METH_KEYWORDS, @DOC:tau@},
    {"qdd", (PyCFunction)(void (*)(void))m_qdd, METH_FASTCALL | METH_KEYWORDS, @DOC:qdd@},
    {"Mdot", (PyCFunction)(void (*)(void))m_Mdot, METH_FASTCALL | METH_KEYWORDS, @DOC:Mdot@},
    {"dM_dq", (PyCFunction)(void (*)(void))m_dM, METH_FASTCALL | METH_KEYWORDS, @DOC:dM_dq@},
    {"friction", (PyCFunction)(void (*)(void))m_friction, METH_FASTCALL | METH_KEYWORDS, @DOC:friction@},
    {NULL, NULL, 0, NULL}
};

