"""The state derivative and the Jacobian as function pointers (footwell/numerics/kernel_pointers.py):
the compiled callers call the native functions, get what direct calls give, and the pointers
are made once per pair of tuples."""

import numba
import numpy as np
import pytest
from numba import types
from numba.experimental import function_type as ft

from footwell.numerics import kernel_pointers as kp
from footwell.numerics.jacobian import jacobian, jacobian_of_evaluated, new_jacobian_workspace
from footwell.numerics.rhs import NOUT, evaluate, new_workspace, outputs_into
from footwell.physics.vehicle_pulse import analytic_pulse
from footwell.simulation import Scenario, design_state, make_inputs, simulate

PULSE = analytic_pulse("half_sine", 0.1, delta_v_m_per_s=35 / 3.6)


@pytest.fixture(scope="module")
def crash(model):
    sc = Scenario(activations={"vasti": 0.2, "soleus": 0.1}, pulse=PULSE, impact_time_s=0.01, end_time_s=0.06)
    r = simulate(model, sc)
    assert r.success
    return sc, r, make_inputs(model, sc, sc.initial_state if sc.initial_state is not None else design_state(model))


def test_numba_calls_the_native_functions_not_their_c_wrappers(model, crash):
    """numba's unboxing of a first-class function asks _get_jit_address for a native address;
    the hook answers it for kernel pointers (without it numba returns 0, and the native-only
    calls would refuse)."""
    _, _, inp = crash
    fe, fj = kp.pointers_for(model.arrays, inp)
    for p, d in ((fe, evaluate), (fj, jacobian_of_evaluated)):
        address = ft._get_jit_address(p, p.signature())
        cres = d.overloads[p.signature().args]
        assert address != 0 and address == cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name)
        # compiled without numba's C wrapper (njit_pointer_target): its address is 0, never called
        assert ft._get_wrapper_address(p, p.signature()) == 0 == cres.library.get_pointer_to_function(cres.fndesc.llvm_cfunc_wrapper_name)
        assert numba.typeof(p) is p.function_type


def test_outputs_through_the_pointer_equal_direct_calls(model, crash):
    _, r, inp = crash
    ts, xs = r.t[::7].copy(), r.x[::7].copy()
    res = np.empty((ts.size, NOUT))
    outputs_into(ts, xs, model.arrays, inp, res)
    ws, dx, row = new_workspace(), np.empty(xs.shape[1]), np.empty(NOUT)
    for i in range(ts.size):
        evaluate(ts[i], xs[i], model.arrays, inp, ws, dx, row)
        assert np.array_equal(row, res[i])


def test_jacobian_in_two_steps_equals_the_split_kernels(model, crash):
    """jacobian() = evaluate + jacobian_of_evaluated, as the integrators call them."""
    _, r, inp = crash
    i = r.t.size // 2
    x = r.x[i].copy()
    J1, J2 = np.empty((24, 24)), np.empty((24, 24))
    d1, d2 = np.empty(24), np.empty(24)
    jws = new_jacobian_workspace()
    assert jacobian(float(r.t[i]), x, model.arrays, inp, new_workspace(), jws, d1, J1) == 0
    ws = new_workspace()
    assert evaluate(float(r.t[i]), x, model.arrays, inp, ws, d2, jws.out1) == 0
    assert jacobian_of_evaluated(float(r.t[i]), x, model.arrays, inp, ws, jws, d2, J2) == 0
    assert np.array_equal(J1, J2) and np.array_equal(d1, d2)


def test_pointers_are_made_once_per_pair_of_tuples(model, crash):
    sc, _, inp = crash
    a = kp.pointers_for(model.arrays, inp)
    assert kp.pointers_for(model.arrays, inp) == a
    inp2 = make_inputs(model, sc, design_state(model))  # new tuple, same types: same pointers
    assert kp.pointers_for(model.arrays, inp2) == a


def test_a_pointer_refuses_a_kernel_of_another_return_type():
    @numba.njit
    def half(x):
        return x / 2.0

    p = kp.KernelPointer(half, types.int64(types.float64))
    with pytest.raises(TypeError, match="returns float64, not int64"):
        p.__wrapper_address__()


def _caller_and_its_ir(pointer_or_function, *args):
    """A compiled caller of a first-class function: its result for ``args``, and its LLVM IR."""
    @numba.njit
    def call(f, *args):
        return f(*args)

    y = call(pointer_or_function, *args)
    (cres,) = call.overloads.values()
    return y, cres.library.get_llvm_str()


def test_a_call_through_a_kernel_pointer_is_lowered_to_the_native_call_alone():
    """Neither numba's C-wrapper fallback (arguments by value through ``fptr_of_...``) nor its
    look-up of the wrapper under the GIL is compiled for a KernelPointer's calls; for a
    first-class function of another signature (a cfunc) numba's own lowering stays."""
    @numba.njit(types.float64(types.float64))
    def thrice(x):
        return 3.0 * x

    y, ir = _caller_and_its_ir(kp.KernelPointer(thrice, types.float64(types.float64)), 2.0)
    assert y == 6.0
    assert "fptr_of_" not in ir and "PyGILState_Ensure" not in ir

    @numba.cfunc(types.float64(types.int64))
    def thrice_c(x):
        return 3.0 * x

    y, ir = _caller_and_its_ir(thrice_c, 2)
    assert y == 6.0
    assert "fptr_of_" in ir


def test_a_first_class_function_without_a_native_address_raises_instead_of_a_fallback():
    """The native-only lowering holds for every function of a kernel pointer's signature (numba
    interns function types by signature). One without a native address, such as a cfunc of that
    very signature, is refused with RuntimeError rather than called through its C wrapper (no
    footwell kernel has such a twin: their signatures hold the model's tuples)."""
    sig = types.float64(types.float64, types.int8)
    kp.KernelPointer(numba.njit(lambda x, k: x * k), sig)

    @numba.cfunc(sig)
    def twin(x, k):
        return x * k

    with pytest.raises(RuntimeError, match="without its native address"):
        _caller_and_its_ir(twin, 2.0, np.int8(3))


def test_compiled_entry_is_the_specialisation_the_dispatcher_ran(model, crash):
    """compiled_entry finds the overload a call through numba's dispatch used: the same compiled
    code, called without the dispatch, writes the same outputs; arguments of types never compiled
    give back the dispatcher itself."""
    from footwell.numerics.rhs import outputs_into_kernel

    _, r, inp = crash
    ts, xs = r.t[::5].copy(), r.x[::5].copy()
    f_eval = kp.pointers_for(model.arrays, inp)[0]
    one, two = np.empty((ts.size, NOUT)), np.full((ts.size, NOUT), np.nan)
    args = (ts, xs, model.arrays, inp, one, f_eval)
    outputs_into_kernel(*args)
    entry = kp.compiled_entry(outputs_into_kernel, args)
    assert entry is not outputs_into_kernel and entry is outputs_into_kernel.overloads[tuple(numba.typeof(a) for a in args)].entry_point
    entry(ts, xs, model.arrays, inp, two, f_eval)
    assert np.array_equal(one, two)
    # float32 times: a specialisation nobody compiled
    assert kp.compiled_entry(outputs_into_kernel, (ts.astype(np.float32), *args[1:])) is outputs_into_kernel


def test_the_integrator_and_the_output_pass_skip_numbas_dispatch_after_their_first_call(model, crash, monkeypatch):
    """A crash with the output pipeline, as the process's first (no remembered entries), calls the
    BDF kernel and the output pass through numba's dispatch once each (the first call compiles or
    loads them; the phase after the impact finds the entry the first phase used) and their
    compiled entries after that; the results are those of a run that always dispatches."""
    import footwell.numerics.kernel_pointers as kpm
    from footwell.simulation import SolverOptions

    sc = Scenario(activations={"vasti": 0.2}, pulse=PULSE, impact_time_s=0.01, end_time_s=0.12, solver=SolverOptions(output_interval_s=1e-4))
    fast = simulate(model, sc)
    found = []

    def counted(dispatcher, args):
        found.append(dispatcher.py_func.__name__)
        return real(dispatcher, args)

    real = kpm.compiled_entry
    monkeypatch.setattr(kpm, "compiled_entry", counted)
    monkeypatch.setattr(kpm, "_ENTRIES", {})
    assert simulate(model, sc).stats == fast.stats
    assert found.count("bdf_resume_kernel") == 1  # before the impact; after it, the same entry
    assert found.count("outputs_into_kernel") == 1
    found.clear()
    again = simulate(model, sc)  # a later simulation: no dispatch at all
    assert found == [] and np.array_equal(again.x, fast.x)
    monkeypatch.setattr(kpm, "compiled_entry", lambda dispatcher, args: dispatcher)  # always through the dispatch
    monkeypatch.setattr(kpm, "_ENTRIES", {})
    slow = simulate(model, sc)
    assert np.array_equal(slow.x, fast.x)
    for name in fast.outputs:
        assert np.array_equal(slow.outputs[name], fast.outputs[name]), name


def test_a_repeated_call_dispatches_again_when_a_checked_argument_changes_type():
    """RepeatedCall: the first call through numba's dispatch, the next through the compiled entry
    while the checked arguments keep their types, through the dispatch again when one changes."""

    @numba.njit
    def total(x, k):
        return x.sum() * k

    def entry_of(*args):
        return total.overloads[tuple(numba.typeof(a) for a in args)].entry_point

    call = kp.RepeatedCall(total, checked=(0,))
    assert call(np.arange(3.0), 2.0) == 6.0
    first = call._entry
    assert first[1] is entry_of(np.arange(3.0), 2.0)
    assert call(np.arange(4.0), 2.0) == 12.0 and call._entry is first  # through the entry
    assert call(np.arange(4), 2.0) == 12.0  # int64: dispatched again, which compiles it
    assert call._entry is not first and call._entry[1] is entry_of(np.arange(4), 2.0)
    assert len(total.overloads) == 2


def test_a_new_repeated_call_finds_the_entry_of_an_earlier_one():
    """The next simulation's RepeatedCall, with arguments of the same types, goes to the compiled
    entry at once; arguments of other types are dispatched (and compiled) as usual."""

    @numba.njit
    def scaled(x, k):
        return x.sum() * k

    class Counted:
        def __init__(self, dispatcher):
            self.dispatcher, self.calls = dispatcher, 0

        def __call__(self, *args):
            self.calls += 1
            return self.dispatcher(*args)

        @property
        def overloads(self):
            return self.dispatcher.overloads

    d = Counted(scaled)
    assert kp.RepeatedCall(d)(np.arange(3.0), 2.0) == 6.0 and d.calls == 1
    assert kp.RepeatedCall(d)(np.arange(5.0), 1.0) == 10.0 and d.calls == 1  # found, not dispatched
    assert kp.RepeatedCall(d)(np.arange(3), 2.0) == 6.0 and d.calls == 2  # int64: another key
    assert kp.RepeatedCall(d)(np.arange(3), 3.0) == 9.0 and d.calls == 2
