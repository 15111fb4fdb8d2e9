"""Convergence with toepan and floorpan intrusion on (issue 13) and the corner contact at the
toepan-floorpan junction on: every crash-phase peak of NM, MN and MX moves by less than 1e-3
(relative) when the braking and crash tolerances are tightened 100x, for an analytic 17 cm ramp with the floorpan following, an analytic ramp with rotation, and
the EV5 test file of examples/toepan_intrusion.toml read by the scenario-file reader (the pattern
of test_restraints_convergence.py). The cases and the comparison are those of
examples/intrusion_convergence.py, which prints the figures docs/model.md section 9.5 quotes."""

import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "examples" / "intrusion_convergence.py"


def _script():
    spec = importlib.util.spec_from_file_location("intrusion_convergence", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


conv = _script()


@pytest.fixture(scope="module")
def braking_states(model):
    # intrusion acts only after the impact: one braking state per tolerance serves every case
    return conv.braking_states(model)


def test_the_file_case_reads_the_example_scenarios_intrusion():
    m = conv.measured_intrusion()
    assert m.floorpan and m.meta  # floorpan = true in the scenario file; the reader's notes
    assert 0.125 < m.final_rearward_m < 0.135  # the synthetic file's 130 mm, rearward positive, offset removed
    assert abs(m.rearward_m[0]) < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("case", list(conv.CASES))
def test_peaks_converge_with_intrusion(model, braking_states, case):
    act, x_b = braking_states
    got = conv.case_peaks(model, case, act, x_b)
    rows = conv.changes(got, case)
    assert {r["crash"] for r in rows} == {"NM", "MN", "MX"} and len(rows) == 11
    assert conv.KNOWN == {}  # no exceptions: 1e-3 for every peak (NM's rearfoot peak with 17 cm
    # moved by 2.3e-3 before the corner contact, its heel unloaded in the wedge under the junction)
    for r in rows:
        assert r["bound"] == conv.BOUND
        assert r["change"] < r["bound"], (case, r)
    # the intrusion did act: MN's rearfoot peak well above the rigid interior's (685 N, docs/intrusion.md)
    mn_rf = next(r["tight_N"] for r in rows if r["crash"] == "MN" and r["peak"] == "F_RF_N")
    assert mn_rf > 1000.0
    worst = max(r["change"] for r in rows if r["crash"] != "NM")
    worst_nm = max(r["change"] for r in rows if r["crash"] == "NM")
    print(f"\n{case}: worst relative change of a crash-phase peak with 100x tighter tolerances: MN and MX {worst:.2e}, NM {worst_nm:.2e}")
