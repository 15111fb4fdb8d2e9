"""Studies with toepan intrusion (issue 13): a factor over intrusion.toepan.rearward_m on a base
with [base.intrusion] (analytic), and a base whose intrusion is read from a test file, run on the
study engine, give the same peaks as the direct simulations, solve braking once (intrusion acts
in crashes only), and report the largest intrusion of each crash."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from footwell.experiments.crash import crash_peaks, crash_scenarios
from footwell.experiments.study import run_study
from footwell.io.pulse_files import read_intrusion
from footwell.io.study_file import load_study
from footwell.simulation import simulate

EV5 = Path(__file__).resolve().parents[2] / "examples" / "data" / "v09002.EV5"

ANALYTIC = """
[study]
name = "intrusion-test"

[base]
crashes = ["MN"]

[base.intrusion]
source = "analytic"
floorpan = true
onset_after_impact_s = 0.01
duration_s = 0.05

[factors.magnitude]
target = "intrusion.toepan.rearward_m"
values = [0.0, 0.12]

[design]
kind = "grid"
"""

FROM_FILE = f"""
[study]
name = "intrusion-file-test"

[base]
crashes = ["MN"]

[base.intrusion]
source = "file"
file = "{EV5.as_posix()}"
format = "ev5"
floorpan = true

[factors.heel_gap]
target = "braking.heel_gap_m"
values = [0.05]

[design]
kind = "grid"
"""


def _study(tmp_path_factory, model, text, name):
    d = tmp_path_factory.mktemp(name)
    p = d / "study.toml"
    p.write_text(text)
    sf = load_study(p, model)
    return sf, run_study(sf, d / "out", model, workers=1, record_timing=False, progress=False, figures=False)


def _direct(res, row, model, intrusion=None):
    rec = json.loads((res.path / "braking" / f"{row['braking_key']}.json").read_text())
    sc = crash_scenarios(model, np.array(rec["end_state"]), rec["activations"])["MN"]
    if intrusion is not None:
        sc = replace(sc, intrusion=intrusion)
    return crash_peaks(simulate(model, sc), sc.pulse.crash_phase_duration_s)


def test_intrusion_factor_study_matches_direct_simulations(tmp_path_factory, model):
    sf, res = _study(tmp_path_factory, model, ANALYTIC, "intrusion_study")
    df = res.frame.sort_values("magnitude")
    assert list(df["status"]) == ["success", "success"]
    assert df["braking_key"].nunique() == 1  # intrusion does not change braking
    assert list(df["max_toepan_intrusion_rearward_m"]) == pytest.approx([0.0, 0.12], abs=1e-12)
    assert df["peak_F_RF_N"].iloc[1] > df["peak_F_RF_N"].iloc[0] + 100.0  # 12 cm of intrusion loads the heel
    for _, row in df.iterrows():
        m = model.with_overrides({**sf.parameters, "intrusion.toepan.rearward_m": float(row["magnitude"])})
        assert m.params["intrusion"]["toepan"]["onset_after_impact_s"] == 0.01 and m.params["intrusion"]["floorpan"]["with_toepan"]
        cp = _direct(res, row, m)
        for k in ("F_RF_N", "F_AT_N", "F_AJ_N", "F_AJC_N"):
            assert row[f"peak_{k[:-2]}_N"] == pytest.approx(cp.peaks[k], rel=1e-9), k


def test_intrusion_from_a_test_file_in_a_study(tmp_path_factory, model):
    sf, res = _study(tmp_path_factory, model, FROM_FILE, "intrusion_file_study")
    row = res.frame.iloc[0]
    assert row["status"] == "success"
    measured = read_intrusion(EV5, fmt="ev5", floorpan=True)
    assert row["max_toepan_intrusion_rearward_m"] == pytest.approx(float(np.max(measured.rearward_m)), rel=0.02)
    assert sf.parameters == {"contact.corner_contact.enabled": True}  # [base.intrusion] switches the corner contact on
    cp = _direct(res, row, model.with_overrides(sf.parameters), measured)
    for k in ("F_RF_N", "F_AT_N", "F_AJ_N", "F_AJC_N"):
        assert row[f"peak_{k[:-2]}_N"] == pytest.approx(cp.peaks[k], rel=1e-9), k
