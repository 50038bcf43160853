"""Batches of the C backend split over threads: the results are bit for bit those of one
thread (np.array_equal) for every batch method, odd batch sizes and batches smaller than the
number of threads; the first failing state of ``qdd`` is the same; the option is validated.

Most checks use a module built with ``KD_MIN_WORK=1`` (every batch that has two vector blocks
is split), so that small batches exercise the slicing; one check uses the packaged threshold
with a batch big enough to be split."""
import warnings

import numpy as np
import pytest

import krondyn
from krondyn import KrondynError, StateError
from krondyn.codegen import BACKENDS, METHODS
from krondyn.codegen.backend import load_module
from krondyn.codegen.c_backend import build_extension, find_compiler, generate_sources
from krondyn.codegen.prepare import prepare

METHODS_ARGS = {"M": 1, "C": 2, "g": 1, "MCg": 2, "tau": 3, "qdd": 3, "Mdot": 2, "dM_dq": 1, "friction": 1}
SIZES = [1, 2, 3, 5, 7, 8, 9, 15, 16, 17, 31, 33, 67, 101]
THREADS = [2, 3, 4, 7, None]


def _load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load(name)


def _low_threshold_kernel(robot, tmp_path, module, free=None, part="main", **kernel_options):
    """The C kernel of *robot* (*part* "main": M, C, g, …; "extra": fk, Jacobians, derivatives)
    built with KD_MIN_WORK=1 (threads for every batch of two vector blocks or more)."""
    from krondyn import __version__
    from krondyn.codegen.extras import extra_programs
    from krondyn.robot import JointType
    comp = find_compiler()
    assert comp is not None, "the tests need a C compiler"
    prepared = prepare(robot, free)
    if part == "main":
        programs = METHODS["spatial"](prepared.robot, prepared.free, cse=True)
    else:
        programs = extra_programs(prepared, cse=True)
    revolute = tuple(link.joint is JointType.REVOLUTE for link in prepared.robot.links)
    sources = generate_sources(programs, n=robot.n, m=len(prepared.free), module=module,
                               robot_name=robot.name, param_names=prepared.free, version=__version__,
                               part=part, revolute=revolute)
    target = build_extension(sources, module, tmp_path, comp, defines={"KD_MIN_WORK": 1})
    loaded = load_module(tmp_path, {"module": module, "file": target.name, "backend": "c"})
    kernel = BACKENDS["c"].kernel(loaded, part, np.array(prepared.defaults, dtype=float), **kernel_options)
    return kernel, loaded.width


@pytest.fixture(scope="module")
def panda_kernel(tmp_path_factory):
    return _low_threshold_kernel(_load("panda"), tmp_path_factory.mktemp("threads-panda"), "_kd_test_threads_panda")


@pytest.fixture(scope="module")
def panda_extra_kernel(tmp_path_factory):
    return _low_threshold_kernel(_load("panda"), tmp_path_factory.mktemp("threads-panda-x"),
                                 "_kd_test_threads_panda_x", part="extra")


EXTRA_ARGS = {"fk": (1, {}), "fk-link": (1, {"link": 3}), "jacobian": (1, {}), "jacobian-link": (1, {"link": 5}),
              "jacobian_dot_qd": (2, {}), "tau_derivatives": (3, {}), "qdd_derivatives": (3, {})}


def _states(n, N, seed):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1.5, 1.5, (N, n)) for _ in range(3)]


def _as_tuple(x):
    return x if isinstance(x, tuple) else (x,)


@pytest.mark.parametrize("method", sorted(METHODS_ARGS))
def test_every_batch_method_is_bit_identical_over_threads(panda_kernel, method):
    kernel, width = panda_kernel
    assert width >= 1 and kernel.threads is None
    fn = getattr(kernel, method)
    for N in SIZES:
        q, qd, x = _states(7, N, seed=N)
        if method == "qdd":
            x = kernel.tau(q, qd, x, threads=1)     # torques that give finite accelerations
        args = [q, qd, x][:METHODS_ARGS[method]] if method != "friction" else [qd]
        one = _as_tuple(fn(*args, threads=1))
        for t in THREADS:
            other = _as_tuple(fn(*args, threads=t))
            assert len(other) == len(one)
            for a, b in zip(one, other):
                assert a.shape == b.shape and np.array_equal(a, b), (method, N, t)
        # and each state equals the same state evaluated alone (vector lanes vs scalar kernel)
        for i in (0, N - 1):
            alone = _as_tuple(fn(*[a[i] for a in args]))
            for a, b in zip(one, alone):
                assert np.allclose(a[i], b, rtol=1e-12, atol=1e-12), (method, N, i)


@pytest.mark.parametrize("method", sorted(EXTRA_ARGS))
def test_task_space_and_derivative_batches_are_bit_identical_over_threads(panda_extra_kernel, method):
    kernel, _ = panda_extra_kernel
    nargs, kwargs = EXTRA_ARGS[method]
    fn = getattr(kernel, method.split("-")[0])
    for N in SIZES:
        q, qd, x = _states(7, N, seed=100 + N)
        if method == "qdd_derivatives":
            x = kernel.tau(q, qd, x) if hasattr(kernel, "tau") else x
        args = [q, qd, x][:nargs]
        one = _as_tuple(fn(*args, **kwargs, threads=1))
        for t in THREADS:
            other = _as_tuple(fn(*args, **kwargs, threads=t))
            for a, b in zip(one, other):
                assert a.shape == b.shape and np.array_equal(a, b), (method, N, t)
        alone = _as_tuple(fn(*[a[N - 1] for a in args], **kwargs))
        for a, b in zip(one, alone):
            assert np.allclose(a[N - 1], b, rtol=1e-12, atol=1e-12), (method, N)


def test_compiled_model_extra_methods_take_threads(tmp_path):
    model = krondyn.compile(_load("planar2r"), threads=1, cache_dir=tmp_path, quiet=True)
    q, qd, qdd = _states(2, 9, seed=5)
    d1 = model.tau_derivatives(q, qd, qdd)
    d2 = model.tau_derivatives(q, qd, qdd, threads=2)
    assert all(np.array_equal(a, b) for a, b in zip(d1, d2))
    assert model._extra.threads == 1


def test_default_threads_and_per_call_override(tmp_path):
    kernel, _ = _low_threshold_kernel(_load("panda"), tmp_path, "_kd_test_threads_one", threads=1)
    assert kernel.threads == 1
    q, qd, _ = _states(7, 45, seed=3)
    M1, C1, g1 = kernel.MCg(q, qd)
    for t in (None, 2, 5):
        M, C, g = kernel.MCg(q, qd, threads=t)
        assert np.array_equal(M, M1) and np.array_equal(C, C1) and np.array_equal(g, g1)


def test_first_failing_state_is_the_same_with_threads(tmp_path):
    """planar2r with a negative first mass (m1 = -1.5): det M(q) < 0 at q2 = 0 and > 0 at
    q2 = pi/2, so qdd must name the first state at q2 = 0, whatever the threads."""
    robot = _load("planar2r")
    kernel, _ = _low_threshold_kernel(robot, tmp_path, "_kd_test_threads_bad", free=["m1"])
    p = np.array([-1.5])
    N = 203
    q = np.zeros((N, 2))
    q[:, 1] = np.pi / 2
    q[56:120:7, 1] = 0.0
    qd = np.zeros((N, 2))
    tau = np.zeros((N, 2))
    M = kernel.M(q, params=p)
    # Independent check of which states are not positive definite (eigenvalues, not Cholesky)
    bad = [i for i in range(N) if np.linalg.eigvalsh(M[i]).min() <= 0]
    ok = [i for i in range(N) if np.linalg.eigvalsh(M[i]).min() > 1e-3]
    assert bad and len(bad) + len(ok) == N and bad[0] > 0, "the states must straddle the boundary clearly"
    # start the batch at a good state, so that the first bad one lies in a later slice
    first = bad[0]
    messages = set()
    for t in (1, 2, 3, None):
        with pytest.raises(StateError) as err:
            kernel.qdd(q, qd, tau, params=p, threads=t)
        messages.add(str(err.value))
    assert messages == {f"qdd: q: M(q) is not positive definite at state {first}"}
    # the states that are positive definite alone do solve, bit-identically over threads
    good = q[ok]
    r1 = kernel.qdd(good, qd[ok], tau[ok], params=p, threads=1)
    assert np.array_equal(r1, kernel.qdd(good, qd[ok], tau[ok], params=p, threads=3))


@pytest.mark.parametrize("bad", [0, -1, -10**30, 1.5, True, "2", None.__class__])
def test_bad_threads_is_a_one_line_error(panda_kernel, bad):
    kernel, _ = panda_kernel
    q = np.zeros((3, 7))
    with pytest.raises(StateError, match=r"^M: threads: expected None \(every processor\) or a positive integer$"):
        kernel.M(q, threads=bad)
    with pytest.raises(KrondynError, match="^threads: expected None"):
        krondyn.compile(_load("planar2r"), threads=bad, quiet=True, cache=False)


def test_huge_thread_counts_are_capped(panda_kernel):
    kernel, _ = panda_kernel
    q, _, _ = _states(7, 40, seed=11)
    assert np.array_equal(kernel.M(q, threads=10**30), kernel.M(q, threads=1))


def test_compiled_model_carries_threads(tmp_path):
    robot = _load("planar2r")
    model = krondyn.compile(robot, threads=1, free=["m2"], cache_dir=tmp_path, quiet=True)
    assert model.threads == 1 and model.with_params([0.5]).threads == 1
    default = krondyn.compile(robot, free=["m2"], cache_dir=tmp_path, quiet=True)
    assert default.threads is None and default.info["cache"] == "hit"   # not in the cache key
    assert krondyn.compile(robot, backend="numpy", cache=False, quiet=True).threads == 1


def test_big_batch_with_the_packaged_threshold(tmp_path):
    """The packaged threshold splits a batch of 10^4 Panda states; still bit-identical."""
    model = krondyn.compile(_load("panda"), cache_dir=tmp_path, quiet=True)
    q, qd, qdd = _states(7, 10_001, seed=7)
    for method, args in (("MCg", (q, qd)), ("tau", (q, qd, qdd))):
        fn = getattr(model, method)
        one = _as_tuple(fn(*args, threads=1))
        two = _as_tuple(fn(*args, threads=2))
        assert all(np.array_equal(a, b) for a, b in zip(one, two)), method



def _module_of(kernel):
    import sys
    return sys.modules[type(kernel).__module__]


def test_threads_follow_the_work_of_each_method(tmp_path):
    """A batch gets a second thread for KD_MIN_WORK of work per thread, the work of a state
    being the operation count of the kernels the method runs (a sin or cos as 90). Measured on
    the idle machine (docs/benchmarks.md, bench_threads.py): two threads lose on 512 Panda
    states of MCg, break even at 1 024 and win from 2 048; τ loses at 1 024 and wins at 2 048;
    g wins from 4 096."""
    from krondyn.codegen.derivatives import spatial_derivative_programs
    robot = _load("panda")
    model = krondyn.compile(robot, cache_dir=tmp_path, quiet=True)
    mod = _module_of(model._kernel)
    prepared = prepare(robot)
    progs = spatial_derivative_programs(prepared.robot, prepared.free)

    def work(name):
        ops = progs[name].ops()
        return ops["total"] + 89 * ops["fun"]
    assert mod.costs["MCg"] == sum(work(k) for k in ("kin", "M", "C", "gk"))
    assert mod.costs["g"] == work("g") and mod.costs["M"] == work("kin") + work("M")
    assert mod.costs["MCg"] > 2 * mod.costs["g"]
    assert mod.min_work == 2 * 10**6
    for method, small, big in (("MCg", 512, 2048), ("g", 2048, 4096), ("tau", 1024, 2048)):
        assert mod.plan(method, small, 2) == 1, (method, small)
        assert mod.plan(method, big, 2) == 2 and mod.plan(method, big, 1) == 1, (method, big)
    assert mod.plan("MCg", 10**7, 256) == 256 and mod.plan("MCg", 10**7, 7) == 7
    assert mod.plan("MCg", 10**5, 0) == min(len(__import__("os").sched_getaffinity(0)), 256)
    with pytest.raises(KeyError):
        mod.plan("nothing", 10, 2)
    with pytest.raises(ValueError, match="threads"):     # as the methods: no negative threads
        mod.plan("MCg", 10**5, -1)
    # the task-space and derivative module, built on first use
    model.tau_derivatives(np.zeros(7), np.zeros(7), np.zeros(7))
    extra = _module_of(model._extra)
    assert extra.costs["tau_derivatives"] == work("kin") + work("dtau")
    assert extra.plan("tau_derivatives", 256, 2) == 1 and extra.plan("tau_derivatives", 1024, 2) == 2
