"""A cold start in two processes, end to end: fresh processes and an empty numba cache.

`compile_in_two_processes` compiles everything a crash simulation needs (its share here, the
Jacobian and the BDF integrator in the second process, whose cache files are adopted), so that
the simulation that follows compiles none of the three largest kernels again and gives the
results of a process that compiled them itself."""

import json
import os
import subprocess
import sys

SCRIPT = r"""
import json, sys
from numba.core import event
compiled = []
class L(event.Listener):
    def on_start(self, ev):
        d = ev.data.get("dispatcher")
        compiled.append(d.py_func.__qualname__ if d is not None else "?")
    def on_end(self, ev):
        pass
from footwell.numerics.compile_ahead import compile_in_two_processes
status = compile_in_two_processes() if sys.argv[1] == "ahead" else "none"
event.register("numba:compile", L())
from footwell.model.model import load_model
from footwell.physics.vehicle_pulse import analytic_pulse
from footwell.simulation import Scenario, simulate
r = simulate(load_model(), Scenario(activations={"vasti": 0.3}, pulse=analytic_pulse("half_sine", 0.1, delta_v_m_per_s=9.7),
                                    impact_time_s=0.01, end_time_s=1.0))
print(json.dumps({"status": status, "compiled": compiled, "peak": float(r.outputs["F_RF_N"].max()), "nfev": r.stats["nfev"]}))
"""


def _run(tmp_path, mode, cache):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    p = subprocess.run([sys.executable, "-c", SCRIPT, mode], env=env, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_a_cold_start_compiled_in_two_processes(tmp_path):
    ahead = _run(tmp_path, "ahead", tmp_path / "cache_a")
    assert ahead["status"] == "two processes"
    big = {"evaluate", "jacobian_of_evaluated", "bdf_resume_kernel", "outputs_into_kernel"}
    assert not big & set(ahead["compiled"]), ahead["compiled"]
    alone = _run(tmp_path, "none", tmp_path / "cache_b")  # one process compiling everything itself
    assert big <= set(alone["compiled"])
    assert ahead["peak"] == alone["peak"] and ahead["nfev"] == alone["nfev"]
