"""Every scenario file in examples/ runs, and writes what `footwell simulate` promises."""

import json
from pathlib import Path

import pytest

from footwell.cli.main import main

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(path, tmp_path):
    out = tmp_path / path.stem
    assert main(["simulate", str(path), "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    r = s["result"]
    assert r["status"] == "success"
    for k in ("peak_F_RF_N", "peak_F_AT_N", "peak_F_AJ_N", "pre_impact_F_RF_N", "pre_impact_F_AT_N", "pre_impact_F_AJ_N", "wall_s"):
        assert k in r
    assert s["injury_assessment"] and all("citation" in row for row in s["injury_assessment"])
    assert s["provenance"]["sha256"]["muscles"] and s["seed"] >= 0 and s["footwell_version"]
    assert (out / "timeseries.csv").stat().st_size > 1000
    assert (out / "fig_kinematics.png").exists()
    assert not (out / "RUN_INCOMPLETE").exists()
    if path.stem == "MX":
        assert (out / "MX_animation.gif").stat().st_size > 10000
    if path.stem == "MN_restraints":  # the [restraints] table reached the model and the summary
        assert all(s["scenario"]["restraints"][b]["enabled"] for b in ("belt_damping", "pretensioner", "load_limiter", "pelvis_back_contact"))
        assert "restraints.pretensioner.enabled" in s["provenance"]["overrides"]
        # the late phase: the hip within 1 cm of the seat-back line (17 cm behind it with the paper's restraints), no HAT rebound
        assert r["min_hip_back_gap_m"] > -0.01 and r["hat_rebound_m"] == 0.0
    elif path.stem in ("MN", "NM", "MX"):  # the paper's restraints: the pelvis passes through the seat back
        assert r["pelvis_through_seat_back"] is True and not any(s["scenario"]["restraints"][b]["enabled"] for b in s["scenario"]["restraints"])
    if path.stem == "MN":
        from footwell.io.exports import read_storage

        mot = read_storage(out / "MN_kinematics.mot")
        assert "knee_angle_r" in mot and len(mot["time"]) > 100
    # the same run again refuses to overwrite
    assert main(["simulate", str(path), "--out", str(out)]) == 2
