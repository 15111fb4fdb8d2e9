"""A cold start's compilation in two processes at once.

With an empty compile cache, the first simulation in a process spends most of its time in
numba compiling the kernels (about 40 s of a 43 s cold ``footwell reproduce`` on the 2-core
development machine, docs/performance.md). Its three largest kernels, the state derivative
(:func:`~footwell.numerics.rhs.evaluate`), the Jacobian
(:func:`~footwell.numerics.jacobian.jacobian_of_evaluated`) and the BDF integrator
(:func:`~footwell.numerics.integrators.bdf_resume_kernel`), do not depend on each other's compiled
code (they are joined by function pointers, footwell.numerics.kernel_pointers), so they can be
compiled side by side:

* :func:`compile_in_two_processes` starts a second Python process (``python -m
  footwell.numerics.compile_ahead --into DIR``) that compiles the Jacobian and the integrator
  into a private cache folder DIR, while this process compiles the state derivative and the
  output pass (the two shares take about as long);
* when the second process is done, its cache files for those kernels are copied into this
  process's numba cache (only where this process has none for them), and their first calls
  load them from there as from any warm cache.

The kernels are compiled for the types of the default model and a default crash. Other models
and scenarios have the same types (footwell builds their arrays with fixed dtypes and ranks);
tests/unit/test_compile_ahead.py checks that a crash simulation asks for these very ones. Whatever goes
wrong in the second process (it fails, is killed, or compiles other types) costs only time:
this process then compiles what it needs itself, as before. Nothing is started when the
kernels are in the cache already, or with ``FOOTWELL_COMPILE_AHEAD=0``. The command line starts
the second process first thing (:class:`SecondProcess`, before it imports the kernels and loads
the model) and stops it again at once if the cache turns out to be warm.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: the environment variable that turns the second process off ("0")
ENV_SWITCH = "FOOTWELL_COMPILE_AHEAD"
#: how long this process waits for the second one before compiling on its own (s)
WAIT_S = 600.0


def _default_problem():
    """The default model's arrays, a default crash's inputs and a state, as simulations make them."""
    from footwell.model.model import load_model
    from footwell.simulation import Scenario, design_state, make_inputs

    model = load_model()
    x0 = design_state(model)
    sc = Scenario(name="compile-ahead", activations=None, initial_state=x0)
    return model, sc, x0, make_inputs(model, sc, x0)


def _bdf_signature(model, sc, x0, inp):
    """numba argument types of bdf_resume_kernel as simulation.run_integrator calls it."""
    import numba
    import numpy as np

    from footwell.numerics import integrators as integ
    from footwell.numerics.kernel_pointers import evaluate_pointer, jacobian_pointer, types_of
    from footwell.simulation import integrator_arguments

    opts = sc.solver
    t_out = np.zeros(2)
    args = integrator_arguments(model.arrays, inp, opts, opts.atol_vector(), x0, 0.0, 0.1, t_out, np.zeros((2, x0.size)))
    mt, it = types_of(model.arrays, inp)
    state = integ.new_bdf_state(x0.size, opts.rtol)
    tail = (np.zeros(4), np.zeros((0, 3)), state, 2, evaluate_pointer(mt, it), jacobian_pointer(mt, it))
    return tuple(numba.typeof(a) for a in args + tail)


def _outputs_signature(model, inp, x0):
    """numba argument types of outputs_into_kernel as rhs.outputs_into calls it."""
    import numba
    import numpy as np

    from footwell.numerics.kernel_pointers import evaluate_pointer, types_of
    from footwell.numerics.rhs import NOUT

    mt, it = types_of(model.arrays, inp)
    args = (np.zeros(2), np.zeros((2, x0.size)), model.arrays, inp, np.zeros((2, NOUT)), evaluate_pointer(mt, it))
    return tuple(numba.typeof(a) for a in args)


def _second_kernels() -> tuple:
    from footwell.numerics import integrators as integ
    from footwell.numerics.jacobian import jacobian_of_evaluated

    return jacobian_of_evaluated, integ.bdf_resume_kernel


def compile_second_half(problem=None) -> tuple:
    """Compile the Jacobian and the BDF integrator (the second process's share, about as long
    as the first's); returns their dispatchers."""
    from footwell.numerics import integrators as integ
    from footwell.numerics.kernel_pointers import jacobian_pointer, types_of

    model, sc, x0, inp = problem or _default_problem()
    jacobian_pointer(*types_of(model.arrays, inp)).__wrapper_address__()  # compiles it
    integ.bdf_resume_kernel.compile(_bdf_signature(model, sc, x0, inp))
    return _second_kernels()


def compile_first_half(problem=None) -> None:
    """Compile the state derivative and the output pass (this process's share)."""
    from footwell.numerics.kernel_pointers import evaluate_pointer, types_of
    from footwell.numerics.rhs import outputs_into_kernel

    model, sc, x0, inp = problem or _default_problem()
    evaluate_pointer(*types_of(model.arrays, inp)).__wrapper_address__()  # compiles it
    outputs_into_kernel.compile(_outputs_signature(model, inp, x0))


def _cache_files(dispatcher) -> tuple[Path, list[Path]]:
    """A cached dispatcher's index file and data files (numba's IndexDataCacheFile layout)."""
    cf = dispatcher._cache._cache_file
    index = Path(cf._index_path)
    base = index.name[: -len(".nbi")]
    return index, sorted(index.parent.glob(base + ".*.nbc"))


def _second_half_cached() -> bool:
    """True when this process's cache holds an index for every kernel of the second half."""
    return all(_cache_files(d)[0].exists() for d in _second_kernels())


class SecondProcess:
    """The second process of a cold start, started when this object is made, so that a caller
    can start it first thing (it compiles the default model's kernels, whatever this process
    does meanwhile) and hand it to :func:`compile_in_two_processes` later. If the cache turns out
    to be warm by then, it is stopped. Nothing is started with ``FOOTWELL_COMPILE_AHEAD=0``.
    :meth:`close` stops it and removes its folder if it was never waited for (call it in a
    ``finally``)."""

    def __init__(self):
        self.t0 = time.perf_counter()
        self.status = None  # set when there is nothing (more) to wait for
        self._child = None
        self._tmp = None
        if os.environ.get(ENV_SWITCH, "1") == "0":
            self.status = "off"
            return
        self._tmp = tempfile.TemporaryDirectory(prefix="footwell-compile-")
        env = dict(os.environ, NUMBA_CACHE_DIR=self._tmp.name, **{ENV_SWITCH: "0"})
        try:
            self._child = subprocess.Popen([sys.executable, "-m", "footwell.numerics.compile_ahead", "--into", self._tmp.name], env=env,
                                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        except OSError as e:
            self.status = f"alone: the second process did not start ({e})"
            self.close()

    def finish(self, log=None, while_waiting=None) -> str:
        """Compile this process's share, run ``while_waiting``, wait for the second process and
        adopt its cache files (see :func:`compile_in_two_processes`); returns the status."""
        if self.status is not None:
            return self.status
        try:
            if _second_half_cached():
                self.status = "cached"
                return self.status
            compile_first_half(_default_problem())
            t_here = time.perf_counter() - self.t0
            if while_waiting is not None:
                while_waiting()
            try:
                out, err = self._child.communicate(timeout=WAIT_S)
            except subprocess.TimeoutExpired:
                self.status = f"alone: the second process took over {WAIT_S:.0f} s"
                return self.status
            if self._child.returncode != 0:
                self.status = f"alone: the second process failed ({(err or '').strip().splitlines()[-1:] or self._child.returncode})"
                return self.status
            copied = _adopt(json.loads(out.strip().splitlines()[-1]))
            if log is not None:
                log(f"compiled in two processes in {time.perf_counter() - self.t0:.1f} s (this one's share {t_here:.1f} s; "
                    f"{copied} kernels from the second)")
            self.status = "two processes"
            return self.status
        finally:
            self.close()

    def close(self) -> None:
        """Stop the second process if it still runs, and remove its cache folder."""
        if self._child is not None and self._child.poll() is None:
            self._child.kill()
            self._child.communicate()
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None


def compile_in_two_processes(log=None, while_waiting=None, second: SecondProcess | None = None) -> str:
    """Compile a cold start's kernels in this process and a second one at once (see the module's
    docstring). ``second``: a :class:`SecondProcess` the caller started earlier; without one,
    nothing is started when the cache is warm or the switch is off. ``while_waiting`` (no
    arguments), if given, runs once this process's share is compiled and before it waits for
    the second: work the caller needs later anyway (such as imports), done while this process
    would otherwise sit idle. Returns what was done: "cached" (nothing to do), "off", "two
    processes", or "alone: <reason>" (the second process failed; this one compiled its own
    share only)."""
    if second is None:
        if os.environ.get(ENV_SWITCH, "1") == "0":
            return "off"
        if _second_half_cached():
            return "cached"
        second = SecondProcess()
    return second.finish(log, while_waiting)  # which stops the second process however it ends


def _adopt(files: dict) -> int:
    """Copy the second process's cache files into this process's cache, for every kernel of
    which this process has no index yet; returns how many kernels were copied."""
    n = 0
    for d in _second_kernels():
        src = files.get(d.py_func.__qualname__)
        index, _ = _cache_files(d)
        if not src or index.exists():
            continue
        try:
            index.parent.mkdir(parents=True, exist_ok=True)
            for f in src["data"]:  # the data first: an index never points at a missing file
                shutil.copy2(f, index.parent / Path(f).name)
            tmp = index.with_suffix(".nbi.tmp")
            shutil.copy2(src["index"], tmp)
            os.replace(tmp, index)
            n += 1
        except OSError:
            continue  # an unwritable cache: this process compiles it at its first call
    return n


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="the second process of compile_in_two_processes (internal)")
    ap.add_argument("--into", required=True, help="the private numba cache folder (NUMBA_CACHE_DIR of this process)")
    args = ap.parse_args(argv)
    if Path(os.environ.get("NUMBA_CACHE_DIR", "")).resolve() != Path(args.into).resolve():
        print("NUMBA_CACHE_DIR must be the --into folder", file=sys.stderr)
        return 2
    files = {}
    for d in compile_second_half():
        index, data = _cache_files(d)
        files[d.py_func.__qualname__] = {"index": str(index), "data": [str(f) for f in data]}
    print(json.dumps(files))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
