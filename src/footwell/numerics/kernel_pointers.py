"""The state derivative and its Jacobian as function pointers for the compiled integrators.

numba links the compiled code of every compiled callee into each compiled caller, and optimises
it and generates machine code for it there once more. The state derivative
(:func:`footwell.numerics.rhs.evaluate`) and the Jacobian
(:func:`footwell.numerics.jacobian.jacobian_of_evaluated`) are the two largest kernels; the
Jacobian, the BDF integrator and the output pass all called the state derivative, so a cold
start compiled its code four times over. The BDF integrator (the default) and the output pass
therefore take the two as *first-class function* arguments (numba's ``FunctionType``), and each
of the four is compiled on its own, once, with no dependence on the others' compiled code; that
also lets them be compiled in two processes side by side (footwell.numerics.compile_ahead). The
other integrators (Rosenbrock, BS3, DOPRI5; off the paper's path) still call them directly.

A call through a pointer is a call of the native function (see
:func:`_install_native_address_hook`); in a loop of evaluations alone it is as fast as a direct
call, while in the BDF integrator it cost about 4 % of the braking integration (the caller is no
longer optimised together with its callee; docs/performance.md, fourth round). Each call of a
kernel from Python costs about 7 us more per pointer argument, for numba's unboxing of it.

A :class:`KernelPointer` is numba's wrapper-address protocol: typing needs only its signature,
so a caller compiles without the callee being compiled; the callee is compiled (or loaded from
the disk cache) the first time its address is asked for, when the caller is first run.
"""

from __future__ import annotations

import numba
from numba._dispatcher import compute_fingerprint
import numba.experimental.function_type  # noqa: F401 (registers the typing of WrapperAddressProtocol)
from numba import types
from numba.core.types.function_type import WrapperAddressProtocol
from numba.core.typing.typeof import typeof_impl

#: the status codes of evaluate and jacobian_of_evaluated
STATUS_TYPE = types.int64
#: a state, derivative or output row: contiguous float64 vectors
VECTOR = types.float64[::1]
MATRIX = types.float64[:, ::1]


class KernelPointer(WrapperAddressProtocol):
    """The address of one compiled specialisation of a numba dispatcher, for compiled callers."""

    def __init__(self, dispatcher, sig):
        self._dispatcher = dispatcher
        self._sig = sig
        self._address = None
        self._jit_address = None
        self.function_type = types.FunctionType(sig)
        _NATIVE_ONLY_PROTOTYPES.add(self.function_type.ftype)

    def signature(self):
        return self._sig

    def _compiled(self):
        d, args = self._dispatcher, self._sig.args
        if args not in d.overloads:
            d.compile(args)
        cres = d.overloads[args]
        if cres.signature.return_type != self._sig.return_type:
            raise TypeError(f"{d.py_func.__qualname__} returns {cres.signature.return_type}, "
                            f"not {self._sig.return_type} as its pointer declares")
        return cres

    def __wrapper_address__(self):
        """The C-ABI wrapper's address, 0 when the kernel is compiled without one (the footwell
        kernels are, footwell.numerics.compile.njit_pointer_target: their calls are
        native-only, :func:`_install_native_call_lowering`). numba's unboxing of a first-class
        function asks for it, and would call the wrapper only without a native address."""
        if self._address is None:
            cres = self._compiled()
            self._address = cres.library.get_pointer_to_function(cres.fndesc.llvm_cfunc_wrapper_name)
        return self._address

    def jit_address(self):
        """The native function's address: numba calls it directly, with its own calling
        convention, as it calls a compiled callee (the C wrapper in between copies every argument
        once more; docs/performance.md, fourth round)."""
        if self._jit_address is None:
            cres = self._compiled()
            self._jit_address = cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name)
        return self._jit_address

    def __repr__(self):
        return f"KernelPointer({self._dispatcher.py_func.__qualname__}, {self._sig})"


def _install_native_address_hook() -> None:
    """Let numba's unboxing of a first-class function find a KernelPointer's native address.

    numba gives a native address (``_get_jit_address``, looked up in
    numba.experimental.function_type at every call) only to its own dispatchers, and calls any
    other first-class function through its C wrapper. This wraps that lookup and the wrapper's
    (``_get_wrapper_address``), for KernelPointer only, returning the addresses it keeps;
    tests/unit/test_kernel_pointers.py checks that it takes effect. Should a numba release stop
    looking it up there, the calls of the footwell kernels (compiled without a C wrapper since
    session 26) would fail at their first call (RuntimeError from the native-only lowering
    below), and those tests first.
    """
    from numba.experimental import function_type as ft

    original_jit, original_wrapper = ft._get_jit_address, ft._get_wrapper_address
    if getattr(original_jit, "footwell_hook", False):
        return

    def _get_jit_address(func, sig):
        if type(func) is KernelPointer:
            return func.jit_address()
        return original_jit(func, sig)

    def _get_wrapper_address(func, sig):
        # numba's own would first check that the (large) signature is precise: ~6 us per call
        if type(func) is KernelPointer:
            return func.__wrapper_address__()
        return original_wrapper(func, sig)

    _get_jit_address.footwell_hook = True
    ft._get_jit_address, ft._get_wrapper_address = _get_jit_address, _get_wrapper_address


#: the function prototypes of every KernelPointer made, whose calls are lowered native-only
_NATIVE_ONLY_PROTOTYPES: set = set()


def _install_native_call_lowering() -> None:
    """Lower a compiled call through a KernelPointer to the native call alone.

    numba lowers every call of a first-class function as three: the native call when the
    function's native address is known, else a call of its C wrapper (the arguments passed as
    one aggregate by value), else a look-up of that wrapper from Python under the GIL. With the
    model's and the inputs' tuples among the arguments (about 450 words) the two fallbacks are
    most of the caller's code: 60 % of the BDF integrator's LLVM IR (2.7 MB, 1.1 MB without them),
    and 0.3-1.9 s of its 8.5-10 s compile time, on the critical path of a cold start
    (docs/performance.md, thirteenth round). A KernelPointer always has the native address (the
    hook above gives it), so a call of a KernelPointer's prototype is the native call alone,
    and a null address raises RuntimeError instead of taking a fallback. numba interns function
    types by signature, so this holds for any first-class function of such a signature; only the
    kernels have one (it holds the model's tuples). The machine code of
    the call taken is what numba makes itself: the same results bit for bit. Should a numba
    release rename the private method patched here, numba's own lowering stays: the same
    results, more to compile. ``FOOTWELL_NATIVE_CALLS=0`` keeps numba's own lowering too (for
    benchmarks/kernel_compile.py's comparison)."""
    import os

    from numba.core import cgutils, lowering

    if os.environ.get("FOOTWELL_NATIVE_CALLS", "1") == "0":
        return

    name = "_Lower__call_first_class_function_pointer"
    original = getattr(lowering.Lower, name, None)
    if original is None or getattr(original, "footwell_hook", False):
        return

    def call_native_only(self, ftype, fname, sig, argvals):
        if ftype not in _NATIVE_ONLY_PROTOTYPES:
            return original(self, ftype, fname, sig, argvals)
        context, builder = self.context, self.builder
        struct = cgutils.create_struct_proxy(self.typeof(fname))(context, builder, value=self.loadvar(fname))
        jit_addr = struct.jit_addr
        with cgutils.if_unlikely(builder, cgutils.is_null(builder, jit_addr)):
            context.call_conv.return_user_exc(builder, RuntimeError, (f"footwell: the kernel pointer {fname} came without "
                                                                       "its native address (numba's first-class function "
                                                                       "unboxing changed?)",))
        fnty = context.call_conv.get_function_type(sig.return_type, sig.args).as_pointer()
        status, res = context.call_conv.call_function(builder, builder.bitcast(jit_addr, fnty), sig.return_type, sig.args, argvals)
        with cgutils.if_unlikely(builder, status.is_error):
            context.call_conv.return_status_propagate(builder, status)
        return res

    call_native_only.footwell_hook = True
    setattr(lowering.Lower, name, call_native_only)


_install_native_address_hook()
_install_native_call_lowering()


@typeof_impl.register(KernelPointer)
def _typeof_kernel_pointer(val, c):
    """The pointer's FunctionType, made once (numba's typing of the protocol makes a new one at
    every call of a kernel that takes it: about 12 us each)."""
    return val.function_type


class _ByIdentity:
    """A memo keyed by the identity of two objects; it holds them, so their ids stay theirs
    while remembered (cleared once it holds ``limit`` entries)."""

    def __init__(self, limit: int):
        self._d: dict = {}
        self._limit = limit

    def get(self, a, b):
        hit = self._d.get((id(a), id(b)))
        return hit[2] if hit is not None and hit[0] is a and hit[1] is b else None

    def put(self, a, b, value):
        if len(self._d) >= self._limit:
            self._d.clear()
        self._d[(id(a), id(b))] = (a, b, value)
        return value


_WORKSPACE_TYPES: dict = {}


def _workspace_type(kind: str):
    """numba type of a fresh evaluation ("rhs") or Jacobian ("jac") workspace, as the compiled
    code makes them: from their Python originals (numpy's arrays are C-contiguous like
    numba's), so that typing a pointer compiles nothing."""
    if kind not in _WORKSPACE_TYPES:
        if kind == "rhs":
            from footwell.numerics.rhs import new_workspace
            _WORKSPACE_TYPES[kind] = numba.typeof(new_workspace.py_func())
        else:
            from footwell.numerics.jacobian import new_jacobian_workspace
            _WORKSPACE_TYPES[kind] = numba.typeof(new_jacobian_workspace.py_func())
    return _WORKSPACE_TYPES[kind]


# by the identity of the (interned) numba types: hashing these large types costs ~0.1 ms
_EVALUATE_POINTERS = _ByIdentity(limit=64)
_JACOBIAN_POINTERS = _ByIdentity(limit=64)


def evaluate_pointer(m_type, inp_type) -> KernelPointer:
    """``evaluate(t, x, m, inp, ws, dx, out)`` for the model-array and input types given."""
    p = _EVALUATE_POINTERS.get(m_type, inp_type)
    if p is None:
        from footwell.numerics.rhs import evaluate

        args = (types.float64, VECTOR, m_type, inp_type, _workspace_type("rhs"), VECTOR, VECTOR)
        p = _EVALUATE_POINTERS.put(m_type, inp_type, KernelPointer(evaluate, STATUS_TYPE(*args)))
    return p


def jacobian_pointer(m_type, inp_type) -> KernelPointer:
    """``jacobian_of_evaluated(t, x, m, inp, ws, jws, dx, J)`` for the types given."""
    p = _JACOBIAN_POINTERS.get(m_type, inp_type)
    if p is None:
        from footwell.numerics.jacobian import jacobian_of_evaluated

        args = (types.float64, VECTOR, m_type, inp_type, _workspace_type("rhs"), _workspace_type("jac"), VECTOR, MATRIX)
        p = _JACOBIAN_POINTERS.put(m_type, inp_type, KernelPointer(jacobian_of_evaluated, STATUS_TYPE(*args)))
    return p


def types_of(m, inp):
    """numba types of a model-array tuple and an input tuple (see :func:`_type_of`)."""
    return _type_of(m), _type_of(inp)


# by the identity of the tuples: a simulation calls its integrator and output pass dozens of
# times with the same two (the inputs of up to 256 simulations stay alive here)
_BY_TUPLES = _ByIdentity(limit=256)


def pointers_for(m, inp) -> tuple[KernelPointer, KernelPointer]:
    """(evaluate, jacobian_of_evaluated) pointers for these model-array and input tuples."""
    hit = _BY_TUPLES.get(m, inp)
    if hit is None:
        mt, it = types_of(m, inp)
        hit = _BY_TUPLES.put(m, inp, (evaluate_pointer(mt, it), jacobian_pointer(mt, it)))
    return hit


_TYPES: dict = {}


def _type_of(tup):
    """numba.typeof(tup), remembered by the tuple's type fingerprint (numba's dispatchers' own
    key of argument types, computed in C: 3 us where typeof takes 0.2-0.8 ms for these tuples)."""
    try:
        fp = compute_fingerprint(tup)
    except (TypeError, ValueError):  # not a type numba fingerprints: typeof on every call
        return numba.typeof(tup)
    t = _TYPES.get(fp)
    if t is None:
        t = _TYPES[fp] = numba.typeof(tup)
    return t


def _arg_type(value):
    """numba's type of one argument, as its dispatcher types it (a KernelPointer: its FunctionType)."""
    if type(value) is KernelPointer:
        return value.function_type
    return _type_of(value)


def compiled_entry(dispatcher, args):
    """The compiled specialisation that ``dispatcher(*args)`` has run, as a callable that skips
    numba's dispatch: its typing of the arguments and its search for the overload. With the
    model's and the inputs' tuples among them, a call of the BDF kernel that does no work took
    45 us through the dispatch and 14 us through the entry (benchmarks/dispatch_cost.py;
    docs/performance.md, ninth round). For a kernel a
    simulation calls again and again with arguments of the same types (:class:`RepeatedCall`
    uses it so). Call it only with
    arguments of the types of ``args``: it converts them as that specialisation expects and does
    not check. The dispatcher itself when no compiled specialisation for these types is found
    (not compiled yet, or numba's internals changed)."""
    try:
        cres = dispatcher.overloads.get(tuple(_arg_type(a) for a in args))
        return dispatcher if cres is None else cres.entry_point
    except (AttributeError, TypeError, ValueError, NotImplementedError):
        return dispatcher



def _entry_key(dispatcher, args):
    """A key of the compiled specialisation ``dispatcher(*args)`` runs: the dispatcher itself and
    the arguments' numba type fingerprints (numba's dispatchers key their own type cache by
    them), a pointer argument by the pointer itself (one per model and input type; the key holds
    the objects, so no id is reused). About 5 us for the BDF kernel's arguments, where hashing
    their numba types takes about 50 us. None where an argument has no fingerprint."""
    try:
        return (dispatcher,) + tuple(a if type(a) is KernelPointer else compute_fingerprint(a) for a in args)
    except (TypeError, ValueError, NotImplementedError):
        return None


#: compiled entries by :func:`_entry_key`, so that a new simulation's first call of a kernel
#: skips numba's dispatch and the look-up of its entry too (a handful of keys per process)
_ENTRIES: dict = {}


class RepeatedCall:
    """Calls of one kernel that a simulation makes again and again with arguments of the same
    types (the BDF kernel between its hand-overs to the output pipeline, the output pass on each
    hand-over). The first call of the process for these argument types goes through numba's
    dispatch, which compiles or loads the kernel; every later one, in this simulation or the
    next, through the compiled entry it used (:func:`compiled_entry`, remembered by
    :func:`_entry_key`). The arguments at the positions ``checked``, new objects from call to
    call, have their numba type fingerprints (computed in C, about 0.3 us an array) compared
    with the first call's, and a change is looked up again; the others must keep their types.
    Threads may share one."""

    def __init__(self, dispatcher, checked: tuple = ()):
        self.dispatcher = dispatcher
        self.checked = checked
        self._entry = None  # (fingerprints of the checked arguments, the compiled entry)

    def __call__(self, *args):
        kinds = tuple(compute_fingerprint(args[i]) for i in self.checked)
        hit = self._entry
        if hit is not None and hit[0] == kinds:
            return hit[1](*args)
        key = _entry_key(self.dispatcher, args)
        entry = None if key is None else _ENTRIES.get(key)
        if entry is not None:
            self._entry = (kinds, entry)
            return entry(*args)
        result = self.dispatcher(*args)
        entry = compiled_entry(self.dispatcher, args)
        if key is not None and entry is not self.dispatcher:
            if len(_ENTRIES) >= 64:
                _ENTRIES.clear()
            _ENTRIES[key] = entry
        self._entry = (kinds, entry)
        return result
