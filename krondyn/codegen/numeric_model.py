r"""The numeric model returned by :func:`krondyn.compile`."""
from __future__ import annotations

import functools
import inspect
import weakref

import numpy as np

from ..errors import KrondynError
from .backend import build_part
from .front import EXTRA_METHODS as _EXTRA
from .front import METHODS as _METHODS
from .front import CompiledModel

__all__ = ["NumericModel", "method_docs"]

#: the task-space methods a model with mimic joints answers from the full robot's model
_TASK = ("fk", "jacobian", "jacobian_dot_qd")


class NumericModel(CompiledModel):
    r"""The :class:`~krondyn.codegen.front.CompiledModel` of the C and NumPy backends (every
    method, its signature and documentation: there).

    Made by :func:`krondyn.compile`. Results are new float64 arrays; a batch gives exactly the
    single-state results. With the C backend every method also takes the keyword ``threads``
    (None: every processor; 1: one thread; default :attr:`threads`): a batch is split over
    that many threads, with the same results bit for bit. The task-space and derivative
    methods are generated and compiled on their first call (the part ``"extra"``,
    :mod:`krondyn.codegen.extras`), through the same build and cache path as the model
    (:func:`krondyn.codegen.backend.build_part`).

    Attributes
    ----------
    backend : {"c", "numpy"}
    threads : int or None
        Threads of a batch call by default (None: every processor the process may
        run on); 1 for the NumPy backend.
    info : dict
        How the model was made: ``key``, ``cache`` ("hit", "built" or
        "off"), ``path``, ``seconds``, ``method``, ``width`` (states per
        vector instruction in batches, C backend), ``ops`` (operation counts
        of the kernels), ``compiler``.

    Examples
    --------
    >>> import numpy as np, krondyn
    >>> model = krondyn.compile(krondyn.load("planar2r"), backend="numpy", cache=False)
    >>> model.M(np.zeros(2)).shape, model.g(np.zeros((5, 2))).shape
    ((2, 2), (5, 2))
    >>> T = model.fk(np.zeros(2), link="tool")
    >>> T.shape, model.jacobian(np.zeros(2)).shape
    ((4, 4), (6, 2))
    """

    def __init__(self, kernel, *, backend: str, robot, free: tuple[str, ...], has_friction: bool,
                 info: dict, extra=None):
        self._kernel = kernel
        self.backend = backend
        self._setup(robot=robot, free=free, has_friction=has_friction, info=info,
                    n=kernel.n if hasattr(kernel, "n") else info["n"])
        self._extra_request = extra
        self._extra = None
        # Fast path: the compiled kernel's methods (which carry these methods'
        # signatures and docstrings) become instance attributes, so that a call
        # costs one C call with no Python frame in between.
        if backend == "c":
            for name in _METHODS:
                setattr(self, name, getattr(kernel, name))

    @property
    def threads(self) -> int | None:
        """Threads of a batch call by default (None: every processor; see :func:`krondyn.compile`)."""
        return getattr(self._kernel, "threads", 1)

    def _default_params(self):
        return self._kernel.params

    def _with_defaults(self, values) -> "NumericModel":
        kernel = type(self._kernel)(self._kernel._m, values) if self.backend == "numpy" \
            else type(self._kernel)(values, threads=self._kernel.threads)
        return NumericModel(kernel, backend=self.backend, robot=self.robot, free=self.free,
                            has_friction=self.has_friction, info=self.info, extra=self._extra_request)

    def _repr_backend(self) -> str:
        return f" backend={self.backend!r}"

    def _extra_kernel(self):
        """The task-space and derivative kernel (built or loaded on first use)."""
        if self._extra is None:
            if self._extra_request is None:
                raise KrondynError("this model was made without its generation request; "
                                   "use krondyn.compile for fk, Jacobians and derivatives")
            req = self._extra_request
            module = build_part(req)[0]
            values = np.array(self._kernel.params, dtype=float)
            threads = {"threads": self._kernel.threads} if req.backend.threaded else {}
            self._extra = req.backend.kernel(module, "extra", values, **threads)
            if self.backend == "c":         # names other than "tool" come back to the front
                self._extra._set_front(functools.partial(_front_call, weakref.ref(self)))
                for name in _EXTRA:
                    if self._mimic is None or name not in _TASK:     # mimic: the front's
                        setattr(self, name, getattr(self._extra, name))
        return self._extra

    # ---- the main kernel (instances of the C backend use the kernel's methods directly)
    def M(self, q, *, params=None):
        return self._kernel.M(q, params=params)

    def C(self, q, qd, *, params=None):
        return self._kernel.C(q, qd, params=params)

    def g(self, q, *, params=None):
        return self._kernel.g(q, params=params)

    def MCg(self, q, qd, *, params=None):
        return self._kernel.MCg(q, qd, params=params)

    def tau(self, q, qd, qdd, *, params=None):
        return self._kernel.tau(q, qd, qdd, params=params)

    def qdd(self, q, qd, tau, *, params=None):
        return self._kernel.qdd(q, qd, tau, params=params)

    def Mdot(self, q, qd, *, params=None):
        return self._kernel.Mdot(q, qd, params=params)

    def dM_dq(self, q, *, params=None):
        return self._kernel.dM_dq(q, params=params)

    def friction(self, qd, *, params=None):
        return self._kernel.friction(qd, params=params)

    # ---- task space and derivatives (built on first use)
    def _frame_arg(self, link):
        """A frame number of the front (n + 1 the tool, n + 2 … the named frames) as the C
        extension's link argument takes it: by name (it takes the user's integers 1..n only)."""
        if self.backend != "c" or not isinstance(link, int) or link <= self.n:
            return link
        return "tool" if link == self.n + 1 else self.robot.frames[link - self.n - 2].name

    def _fk(self, q, link=None, *, params=None):
        return self._extra_kernel().fk(q, self._frame_arg(link), params=params)

    def _jacobian(self, q, link="tool", *, params=None):
        return self._extra_kernel().jacobian(q, self._frame_arg(link), params=params)

    def _jacobian_all(self, q, *, params=None):
        return self._extra_kernel().jacobian_all(q, params=params)

    def _jacobian_dot_qd(self, q, qd, link="tool", *, params=None):
        return self._extra_kernel().jacobian_dot_qd(q, qd, self._frame_arg(link), params=params)

    def tau_derivatives(self, q, qd, qdd, *, params=None):
        return self._extra_kernel().tau_derivatives(q, qd, qdd, params=params)

    def qdd_derivatives(self, q, qd, tau, *, params=None):
        return self._extra_kernel().qdd_derivatives(q, qd, tau, params=params)


def _front_call(model_ref, fn: str, args: tuple, kwargs: dict):
    """A C extra kernel's call with a named frame, through the front's method (which resolves
    and composes it, then calls the kernel with link frames only); ``threads`` is the kernel's."""
    model = model_ref()
    if model is None:                # pragma: no cover (the model owns the kernel)
        raise KrondynError(f"{fn}: the model of this kernel is gone")
    kwargs.pop("threads", None)
    return getattr(CompiledModel, fn)(model, *args, **kwargs)


def method_docs() -> dict:
    """Method name → docstring with a text signature (``name($self, …)\\n--\\n\\n…``)
    for the compiled kernels, so that ``help()`` and :func:`inspect.signature`
    show the same as for the methods of :class:`~krondyn.codegen.front.CompiledModel`."""
    out = {}
    for name in _METHODS + _EXTRA:
        f = getattr(CompiledModel, name)
        sig = str(inspect.signature(f)).replace("(self", "($self", 1)
        out[name] = f"{name}{sig}\n--\n\n{inspect.getdoc(f)}"
    return out
