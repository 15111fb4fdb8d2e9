"""The state derivative and its Jacobian as function pointers for the compiled integrators.

numba links the compiled code of every compiled callee into each compiled caller, and optimises
it and generates machine code for it there once more. The state derivative
(:func:`footwell.numerics.rhs.evaluate`) and the Jacobian
(:func:`footwell.numerics.jacobian.jacobian_of_evaluated`) are the two largest kernels, and the
BDF integrator, the Rosenbrock integrator and the output pass all call them, so a cold start
compiled the state derivative's code four times over. The integrators on the paper's path and
the output pass therefore take them as *first-class function* arguments (numba's
``FunctionType``): a call through the pointer costs what a direct call costs (one indirect call
through numba's C wrapper, measured at about 1 ns), and each of the three is compiled on its own,
once, with no dependence on the others' compiled code. That also lets them be compiled in two
processes side by side (footwell.numerics.compile_ahead).

A :class:`KernelPointer` is numba's wrapper-address protocol: typing needs only its signature,
so a caller compiles without the callee being compiled; the callee is compiled (or loaded from
the disk cache) the first time its address is asked for, when the caller is first run.
"""

from __future__ import annotations

import numba
import numba.experimental.function_type  # noqa: F401 (registers the typing of WrapperAddressProtocol)
from numba import types
from numba.core.types.function_type import WrapperAddressProtocol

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

    def signature(self):
        return self._sig

    def __wrapper_address__(self):
        if self._address is None:
            d, args = self._dispatcher, self._sig.args
            if args not in d.overloads:
                d.compile(args)
            cres = d.overloads[args]
            if cres.signature.return_type != self._sig.return_type:
                raise TypeError(f"{d.py_func.__qualname__} returns {cres.signature.return_type}, "
                                f"not {self._sig.return_type} as its pointer declares")
            self._address = cres.library.get_pointer_to_function(cres.fndesc.llvm_cfunc_wrapper_name)
        return self._address

    def __repr__(self):
        return f"KernelPointer({self._dispatcher.py_func.__qualname__}, {self._sig})"


_POINTERS: dict = {}
_WORKSPACE_TYPES: dict = {}


def _workspace_type(kind: str):
    """numba type of a fresh evaluation ("rhs") or Jacobian ("jac") workspace, as the compiled
    code makes them (its arrays are C-contiguous like numpy's)."""
    if kind not in _WORKSPACE_TYPES:
        if kind == "rhs":
            from footwell.numerics.rhs import new_workspace
            _WORKSPACE_TYPES[kind] = numba.typeof(new_workspace())
        else:
            from footwell.numerics.jacobian import new_jacobian_workspace
            _WORKSPACE_TYPES[kind] = numba.typeof(new_jacobian_workspace())
    return _WORKSPACE_TYPES[kind]


def _pointer(dispatcher, argtypes):
    key = (dispatcher, argtypes)
    p = _POINTERS.get(key)
    if p is None:
        p = _POINTERS[key] = KernelPointer(dispatcher, STATUS_TYPE(*argtypes))
    return p


def evaluate_pointer(m_type, inp_type) -> KernelPointer:
    """``evaluate(t, x, m, inp, ws, dx, out)`` for the model-array and input types given."""
    from footwell.numerics.rhs import evaluate

    return _pointer(evaluate, (types.float64, VECTOR, m_type, inp_type, _workspace_type("rhs"), VECTOR, VECTOR))


def jacobian_pointer(m_type, inp_type) -> KernelPointer:
    """``jacobian_of_evaluated(t, x, m, inp, ws, jws, dx, J)`` for the types given."""
    from footwell.numerics.jacobian import jacobian_of_evaluated

    return _pointer(jacobian_of_evaluated, (types.float64, VECTOR, m_type, inp_type, _workspace_type("rhs"),
                                            _workspace_type("jac"), VECTOR, MATRIX))


def types_of(m, inp):
    """numba types of a model-array tuple and an input tuple (typeof walks every field; about
    as long as one evaluation's compiled call, so callers in loops keep the result)."""
    return numba.typeof(m), numba.typeof(inp)
