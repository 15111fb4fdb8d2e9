"""With every option beyond the paper off (the defaults), `footwell reproduce` gives the numbers it
gave before those options existed (tests/data/reproduction_reference.json, written by
tests/data/make_reproduction_reference.py at the commit it names).

The bound is 1e-9 relative in the environment the reference was made in (its ``environment``:
library versions and the CPU numba compiles for): far below any printed digit. Elsewhere it is
1e-3, the tolerance convergence bound: the 4 s braking simulation and the crash amplify the
last-bit differences another CPU's exp and log or another library build make to about 1e-4
(6.4e-5 in MN's F_RF on session 20's host, with the code unchanged). In any environment
tests/integration/test_derivative_reference.py holds the model itself to 1e-10."""

import json
from pathlib import Path

import pytest

from footwell.experiments.reproduce import reproduce

from tests.data.make_reproduction_reference import ELSEWHERE_REL, elsewhere_abs, reference, same_environment

REF = json.loads((Path(__file__).parents[1] / "data" / "reproduction_reference.json").read_text())
#: bit-level where the reference was made; the convergence bound elsewhere (module docstring)
SAME_ENVIRONMENT = same_environment()


@pytest.fixture(scope="module")
def now(tmp_path_factory, model):
    return reference(reproduce(model, tmp_path_factory.mktemp("ref") / "out", progress=lambda s: None))


def _same(a, b, where):
    if a is None or b is None:
        assert a is None and b is None, where
    else:
        rel, floor = (1e-9, 1e-12) if SAME_ENVIRONMENT else (ELSEWHERE_REL, elsewhere_abs(where))
        assert a == pytest.approx(b, rel=rel, abs=floor), where


def test_braking_optimum_unchanged(now):
    for m, v in REF["braking_activations"].items():
        _same(now["braking_activations"][m], v, m)
    _same(now["forefoot_force_N"], REF["forefoot_force_N"], "forefoot_force_N")
    _same(now["heel_gap_m"], REF["heel_gap_m"], "heel_gap_m")


@pytest.mark.parametrize("name", ["NM", "MN", "MX"])
def test_crash_peaks_unchanged(now, name):
    assert now[name].keys() == REF[name].keys()
    for k, v in REF[name].items():
        _same(now[name][k], v, f"{name} {k}")


def test_which_points_enter_the_corner_wedge_in_the_reproduction(model):
    """The corner contact (contact.corner_contact) is off by default, so the numbers above are the
    paper's model's. Where it would act: no point enters the wedge under the toepan-floorpan
    junction in the braking simulation or in the MN and MX crashes; NM's relaxed right heel
    (point 0) does, 61-90 ms after the impact, up to 8 mm deep (docs/model.md section 5), which is
    why the option is not on by default. Counts over the runs' output samples, printed."""
    import sys

    import numpy as np

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit"))
    from corner_helpers import poses_at, wedge_points

    from footwell.experiments.crash import crash_scenarios, run_crashes
    from footwell.experiments.run_scenario import braking_optimum
    from footwell.experiments.braking import BrakingTargets
    from footwell.model.assembly import surface_corners
    from footwell.simulation import Scenario, design_state, make_inputs, simulate

    A = model.arrays
    assert A.corners is None  # off (a type: compiled without the corner code)
    probe = A._replace(corner_contact=True, corners=surface_corners(A.surfaces))
    opt = braking_optimum(model)
    bsc = Scenario(name="braking", activations=dict(opt.activations), initial_state=design_state(model), pulse=None,
                   end_time_s=BrakingTargets().duration_s)
    runs = {"braking": (bsc, simulate(model, bsc))}
    scs = crash_scenarios(model, opt.evaluation.end_state, opt.activations)
    res = run_crashes(model, scs)
    runs.update({n: (scs[n], res[n]) for n in ("NM", "MN", "MX")})
    counts = {}
    for name, (sc, r) in runs.items():
        inp = make_inputs(model, sc, sc.initial_state)
        hits = [(float(t), w) for t, x in zip(r.t, r.x) if (w := wedge_points(probe, poses_at(A, inp, float(t)), x))]
        deepest = max((d for _, w in hits for _, _, d in w), default=0.0)
        points = sorted({i for _, w in hits for i, _, _ in w})
        counts[name] = (len(hits), r.t.size, deepest, points, (hits[0][0], hits[-1][0]) if hits else None)
        print(f"\n{name}: {len(hits)} of {r.t.size} samples with a point in the corner wedge, deepest {1e3 * deepest:.2f} mm, points {points}"
              + (f", t = {hits[0][0]:.4f}-{hits[-1][0]:.4f} s" if hits else ""))
    assert counts["braking"][0] == 0 and counts["MN"][0] == 0 and counts["MX"][0] == 0
    assert counts["NM"][0] > 0 and counts["NM"][3] == [0] and counts["NM"][2] < 0.01
