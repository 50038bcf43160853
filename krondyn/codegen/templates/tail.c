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
