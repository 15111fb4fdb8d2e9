"""A study varies the restraint options by their parameter names (issue 13): a factor over
restraints.pretensioner.enabled on a base with [base.restraints], run on the study engine, gives
the same peaks as the direct simulation of each setting, and solves braking once (the belt
options act in crashes only)."""

import json

import numpy as np
import pytest

from footwell.experiments.crash import crash_peaks, crash_scenarios
from footwell.experiments.study import run_study
from footwell.io.study_file import load_study
from footwell.simulation import simulate

STUDY = """
[study]
name = "restraints-test"

[base]
crashes = ["MN"]

[base.restraints]
pelvis_back_contact = true

[base.restraints.load_limiter]
shoulder_force_N = 4500.0

[factors.pretensioner]
target = "restraints.pretensioner.enabled"
values = [false, true]

[design]
kind = "grid"
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory, model):
    d = tmp_path_factory.mktemp("restraints_study")
    p = d / "restraints.toml"
    p.write_text(STUDY)
    sf = load_study(p, model)
    return sf, run_study(sf, d / "out", model, workers=1, record_timing=False, progress=False, figures=False)


def test_restraint_factor_study_matches_direct_simulations(run, model):
    sf, res = run
    df = res.frame.sort_values("pretensioner")
    assert list(df["status"]) == ["success", "success"] and list(df["pretensioner"]) == [False, True]
    assert df["braking_key"].nunique() == 1  # the pretensioner does not change braking
    peaks = df["peak_F_RF_N"].to_numpy()
    assert abs(peaks[1] - peaks[0]) > 1.0  # the option changes the crash
    row = df.iloc[1]
    m = model.with_overrides({**sf.parameters, "restraints.pretensioner.enabled": True})
    assert m.params["restraints"]["pelvis_back_contact"]["enabled"] and m.params["restraints"]["load_limiter"]["shoulder_force_N"] == 4500.0
    rec = json.loads((res.path / "braking" / f"{row['braking_key']}.json").read_text())
    x_b, act = np.array(rec["end_state"]), rec["activations"]
    sc = crash_scenarios(m, x_b, act)["MN"]
    cp = crash_peaks(simulate(m, sc), sc.pulse.crash_phase_duration_s)
    for k in ("F_RF_N", "F_AT_N", "F_AJ_N", "F_AJC_N"):
        assert row[f"peak_{k[:-2]}_N"] == pytest.approx(cp.peaks[k], rel=1e-9), k
