"""The one place that decides how footwell compiles its numerical kernels.

All kernels are compiled by numba ahead of their first call and cached on disk next to the
package (or in NUMBA_CACHE_DIR), so a command-line call does not compile again.
"""

from __future__ import annotations

import numba

#: Decorator for every compiled kernel: no Python objects, cached, GIL released.
njit = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy")
