"""The one place that decides how footwell compiles its numerical kernels.

All kernels are compiled by numba ahead of their first call and cached on disk next to the
package (or in NUMBA_CACHE_DIR), so a command-line call does not compile again.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
from pathlib import Path

import numba

_PACKAGE = Path(__file__).resolve().parents[1]
#: the modules whose functions are compiled, or inlined into compiled functions
_KERNEL_DIRS = ("physics", "numerics", "model")


def _cache_folders() -> list[Path]:
    """The folders numba keeps the kernel modules' caches in, one per kernel directory: its
    ``__pycache__``, or with NUMBA_CACHE_DIR set numba's folder for that directory there
    (numba.core.caching: the directory's name and the SHA-1 of its path)."""
    from numba.core import config

    in_tree = [_PACKAGE / d / "__pycache__" for d in _KERNEL_DIRS]
    if not config.CACHE_DIR:
        return in_tree
    try:  # numba's own rule, a private helper: a numba without it must not stop the import
        from numba.core.caching import _CacheLocator

        subpath = _CacheLocator.get_suitable_cache_subpath
    except (ImportError, AttributeError):
        return in_tree
    return [Path(config.CACHE_DIR) / subpath(str(_PACKAGE / d / "x.py")) for d in _KERNEL_DIRS]


def _drop_stale_caches() -> None:
    """Remove numba's on-disk caches when any kernel source changed.

    numba checks a cached function against its own source file only; a helper inlined from
    another module (``inline="always"``, e.g. the muscle curves inside the state derivative)
    can change without invalidating the caller's cache, which then runs the old code. So the
    caches are keyed here by a hash of every kernel module: a change to any of them drops them
    all (they are rebuilt on first use), wherever numba keeps them now (:func:`_cache_folders`;
    each place has its own stamp). Unwritable trees (a read-only install) are left alone.
    """
    digest = hashlib.sha256()
    files = sorted(f for d in _KERNEL_DIRS for f in (_PACKAGE / d).glob("*.py"))
    for f in files:
        digest.update(f.name.encode())
        digest.update(f.read_bytes())
    folders = _cache_folders()
    stamp = folders[_KERNEL_DIRS.index("numerics")] / "kernels.sha256"
    new = digest.hexdigest()
    try:
        if stamp.exists() and stamp.read_text() == new:
            return
        for folder in folders:
            for cached in folder.glob("*.nb[ic]"):
                cached.unlink()
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(new)
    except OSError:
        pass


_drop_stale_caches()

#: Decorator for every compiled kernel: no Python objects, cached, GIL released. Without the C
#: wrapper numba makes by default for calls from C (cfuncs, first-class functions): nothing
#: calls these so, and for a kernel taking the model's tuple of ~50 arrays it is a sizeable
#: part of its compiled code.
njit = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy", no_cfunc_wrapper=True)

#: Decorator for the small helpers the state derivative calls in its loops: inlined into the
#: caller by numba itself, so the arrays they take need no reference counting per call
#: (measured: frames, mass matrix and Cholesky 0.84 -> 0.44 us).
njit_inline = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy", inline="always", no_cfunc_wrapper=True)

#: Decorator for the state derivative itself, which allocates nothing (its scratch arrays come
#: in a Workspace): compiled without numba's reference-counting runtime, so that reading the
#: ~50 arrays of its model, input and workspace tuples costs no atomic increments and
#: decrements (measured: about 0.8 us of a 2.6 us evaluation). Such a function must not
#: create arrays; numba refuses to compile it if it does.
njit_noalloc = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy", _nrt=False, no_cfunc_wrapper=True)

#: The state derivative and the Jacobian, which the integrators call as first-class functions
#: (numerics/kernel_pointers.py): ``njit_noalloc``. Until session 26 they kept numba's C
#: wrapper, whose address numba asks for; its calls are native-only now, so a KernelPointer
#: answers 0 for it, and not compiling the wrapper took about 0.6 s off a cold start's
#: critical path, the Jacobian's compile share (docs/performance.md, thirteenth round).
njit_pointer_target = njit_noalloc


def pruned_when_none(absent):
    """Decorator for a helper whose first argument is an option's switch, None while the option
    is off: numba compiles a call of it, inlined into the caller, as the decorated function when
    that argument is not None and as ``absent`` (same parameters) when it is. So the paper's
    model is compiled without the option's code, and without a function of its own for the
    helper (each such function, with the model's tuple among its arguments, cost 0.1-0.45 s of a
    cold start to compile however little it did; docs/performance.md, fifth round).

    Made with numba's ``overload(..., inline="always")``: the typing function and a Python
    stand-in (for calls from Python) are written with the decorated function's own parameter
    names, which numba requires of an overload's implementations.
    """
    from numba.core import types
    from numba.extending import overload

    def decorate(present):
        params = list(inspect.signature(present).parameters)
        if list(inspect.signature(absent).parameters) != params:
            raise TypeError(f"{absent.__name__} must take the parameters of {present.__name__}: {params}")
        args = ", ".join(params)
        scope = {"absent": absent, "present": present, "types": types}
        exec(f"def helper({args}):\n    return (absent if {params[0]} is None else present)({args})\n"
             f"def typer({args}):\n    return absent if isinstance({params[0]}, types.NoneType) else present\n", scope)
        helper = functools.update_wrapper(scope["helper"], present)
        overload(helper, inline="always")(scope["typer"])
        return helper

    return decorate
