"""The one place that decides how footwell compiles its numerical kernels.

All kernels are compiled by numba ahead of their first call and cached on disk next to the
package (or in NUMBA_CACHE_DIR), so a command-line call does not compile again.
"""

from __future__ import annotations

import numba

#: Decorator for every compiled kernel: no Python objects, cached, GIL released.
njit = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy")

#: Decorator for the small helpers the state derivative calls in its loops: inlined into the
#: caller by numba itself, so the arrays they take need no reference counting per call
#: (measured: frames, mass matrix and Cholesky 0.84 -> 0.44 us).
njit_inline = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy", inline="always")

#: Decorator for the state derivative itself, which allocates nothing (its scratch arrays come
#: in a Workspace): compiled without numba's reference-counting runtime, so that reading the
#: ~50 arrays of its model, input and workspace tuples costs no atomic increments and
#: decrements (measured: about 0.8 us of a 2.6 us evaluation). Such a function must not
#: create arrays; numba refuses to compile it if it does.
njit_noalloc = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy", _nrt=False)
