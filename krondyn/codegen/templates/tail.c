static void kernel_dealloc(Kernel *self)
{
    Py_CLEAR(self->front);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "@MODULE@.Kernel",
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

static struct PyModuleDef moduledef = {PyModuleDef_HEAD_INIT, "@MODULE@", "krondyn generated kernels", -1,
                                       module_methods, NULL, NULL, NULL, NULL};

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
    PyObject *costs = PyDict_New();
    for (int i = 0; costs != NULL && method_costs[i].name != NULL; i++) {
        PyObject *v = PyFloat_FromDouble(method_costs[i].cost);
        if (v == NULL || PyDict_SetItemString(costs, method_costs[i].name, v) < 0) Py_CLEAR(costs);
        Py_XDECREF(v);
    }
    if (costs == NULL || PyModule_AddObject(m, "costs", costs) < 0) { Py_XDECREF(costs); Py_DECREF(m); return NULL; }
    return m;
}
