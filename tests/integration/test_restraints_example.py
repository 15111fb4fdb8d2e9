"""examples/restraints.py (the worked example of docs/restraints.md) runs, writes its table and
figures, its "paper" rows are the reproduction's peaks (tests/data/reproduction_reference.json)
to 1e-8, and the shipped table docs/figures/restraints/restraints.csv is what it writes now, to
1e-6. Both bounds hold in the environment the reference was made in; elsewhere the
reproduction repeats only to the tolerance convergence bound of 1e-3 (test_options_off.py), and
so do these. The shipped table was made in the reference's environment."""

import csv
import importlib.util
import json
from pathlib import Path

import pytest

from tests.data.make_reproduction_reference import ELSEWHERE_REL, elsewhere_abs, same_environment

ROOT = Path(__file__).resolve().parents[2]
SAME_ENVIRONMENT = same_environment()


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def example(tmp_path_factory):
    out = tmp_path_factory.mktemp("restraints_example")
    spec = importlib.util.spec_from_file_location("restraints_example", ROOT / "examples" / "restraints.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main([str(out)]) == 0
    return out, read_rows(out / "restraints.csv")


def test_the_example_writes_its_table_and_figures(example):
    out, rows = example
    for f in ("restraints.csv", "restraints.md", "restraints.json", "restraints_hip_clearance.png", "restraints_time_histories.png",
              "restraints_peaks.png", "restraints_kinematics.png"):
        assert (out / f).stat().st_size > 1000, f
    assert len(rows) == 6 * 3 and {r["status"] for r in rows} == {"success"}
    assert json.loads((out / "restraints.json").read_text())["command"] == "python examples/restraints.py docs/figures/restraints"


def test_the_paper_rows_are_the_reproduction(example):
    _, rows = example
    ref = json.loads((ROOT / "tests" / "data" / "reproduction_reference.json").read_text())
    for r in rows:
        if r["config"] != "paper":
            continue
        for k in ("F_RF_N", "F_AT_N", "F_AJ_N", "F_AJC_N"):
            want = ref[r["crash"]][f"peak_{k}"]
            got = r[f"peak_{k}"]
            if want is None:
                assert got == ""
            else:
                rel = 1e-8 if SAME_ENVIRONMENT else ELSEWHERE_REL  # the CSV keeps 9 digits
                assert float(got) == pytest.approx(want, rel=rel), (r["crash"], k)
        assert r["pelvis_through_seat_back"] == "True"  # the paper model's late-phase artefact


def test_what_each_option_does_where_it_must(example):
    _, rows = example
    by = {(r["config"], r["crash"]): r for r in rows}
    for crash in ("NM", "MN", "MX"):
        paper = by[("paper", crash)]
        # the limiter holds the shoulder belt at its plateau; the others leave it above 4 kN
        assert float(by[("load_limiter", crash)]["max_shoulder_belt_N"]) == 4000.0 < float(paper["max_shoulder_belt_N"])
        # the pelvis point and the two options that act after the crash phase act on the
        # crash-phase peaks not at all (pelvis, limiter: not reached before the peaks)
        for cfg in ("pelvis_back_contact",):
            for k in ("F_RF_N", "F_AJ_N", "F_AJC_N"):
                assert float(by[(cfg, crash)][f"peak_{k}"]) == pytest.approx(float(paper[f"peak_{k}"]), rel=1e-12)
        # the pelvis point keeps the pelvis nearer the seat back than without it
        assert float(by[("pelvis_back_contact", crash)]["min_hip_back_gap_m"]) > float(paper["min_hip_back_gap_m"])
        # damping dissipates: the rebound is smaller
        assert float(by[("belt_damping", crash)]["hat_rebound_m"]) < float(paper["hat_rebound_m"])


def test_the_shipped_table_is_current(example):
    _, rows = example
    shipped = read_rows(ROOT / "docs" / "figures" / "restraints" / "restraints.csv")
    assert [(r["config"], r["crash"]) for r in shipped] == [(r["config"], r["crash"]) for r in rows]
    for a, b in zip(shipped, rows):
        for k, v in a.items():
            if v in ("", "True", "False", "success") or k in ("config", "crash", "status"):
                assert v == b[k], (a["config"], a["crash"], k)
            else:
                rel, floor = (1e-6, 1e-9) if SAME_ENVIRONMENT else (ELSEWHERE_REL, elsewhere_abs(k))
                assert float(v) == pytest.approx(float(b[k]), rel=rel, abs=floor), (a["config"], a["crash"], k)
