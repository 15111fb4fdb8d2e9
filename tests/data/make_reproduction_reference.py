"""Write tests/data/reproduction_reference.json: the full-precision results of `footwell reproduce`
on the built-in defaults, first captured before any of the options beyond the paper (issue 13)
existed (commit 55a2da7), and captured again at the commit it names when issue 12's BDF began to
carry its Newton convergence rate from one step to the next: that moved every number by at most
3.2e-4 relative (NM's pre-impact forces; the crash peaks by at most 2.2e-4), inside the 1e-3 that
the tolerance convergence tests allow, and no option was touched in between. Captured a third
time at session 19, when the braking runs' Newton tolerance (0.3 of the error weights) and the
crash rtol (3e-6 instead of 1e-5) changed: every crash peak moved by at most 2.5e-4 relative
(NM's F_RF), every other number by at most 1.3e-4; again no option was touched.

    python tests/data/make_reproduction_reference.py

Captured a fourth time at session 20 with no change to the code, on a new host: there the same
commit moved MN's F_RF by 6.4e-5 relative. The braking optimum differed from the stored one in
the 16th digit, and the 4 s braking simulation and the crash amplify such last-bit differences
(another CPU's exp and log, other library builds) to about 1e-4. So the reference now also
records the environment it was made in (``environment``).

tests/integration/test_options_off.py checks that the reproduction still gives these numbers with
every option off: to 1e-9 in the environment they were made in, to the tolerance convergence
bound of 1e-3 elsewhere. Rerun this only when a change is meant to move the paper's reproduction
(or to capture a new environment, with no change to the code), and say so in the commit.
"""

import json
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

from footwell.experiments.reproduce import reproduce
from footwell.model.model import load_model

KEYS = ("peak_F_RF_N", "peak_F_AT_N", "peak_F_AJ_N", "peak_F_AJC_N", "pre_impact_F_RF_N", "pre_impact_F_AT_N",
        "pre_impact_F_AJ_N", "time_of_peak_F_RF_s", "time_of_peak_F_AT_s", "time_of_peak_F_AJ_s")


def reference(summary: dict) -> dict:
    out = {"braking_activations": summary["braking"]["activations"],
           "forefoot_force_N": summary["braking"]["forefoot_force_N"], "heel_gap_m": summary["braking"]["heel_gap_m"]}
    for name, sc in summary["scenarios"].items():
        out[name] = {k: sc.get(k) for k in KEYS if k in sc}
    return out


def environment() -> dict:
    """What, besides the code, the reproduction's last digits depend on: the numerical
    libraries' versions and the CPU numba compiles for."""
    import llvmlite
    import llvmlite.binding as llvm
    import numba
    import numpy
    import scipy

    return {"python": platform.python_version(), "numpy": numpy.__version__, "scipy": scipy.__version__,
            "numba": numba.__version__, "llvmlite": llvmlite.__version__, "cpu": llvm.get_host_cpu_name(),
            "cpu_features": llvm.get_host_cpu_features().flatten()}


#: how closely a value must repeat the reference's outside its environment: the tolerance
#: convergence bound, relative, and an absolute floor (a peak's time, in s, may move by a few
#: output samples on a flat top)
ELSEWHERE_REL = 1e-3


def elsewhere_abs(key: str) -> float:
    return 5e-4 if key.endswith("_s") else 1e-6


def same_environment() -> bool:
    """Whether this process runs in the environment tests/data/reproduction_reference.json was
    made in (environment()): there the reproduction repeats to the last bit; elsewhere only to
    the tolerance convergence bound (module docstring)."""
    ref = json.loads(Path(__file__).with_name("reproduction_reference.json").read_text())
    return ref.get("environment") == environment()


def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        summary = reproduce(load_model(), Path(d) / "out", progress=lambda s: None)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    data = {"produced_by": "python tests/data/make_reproduction_reference.py", "commit": commit, "environment": environment(),
            **reference(summary)}
    path = Path(__file__).with_name("reproduction_reference.json")
    path.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
