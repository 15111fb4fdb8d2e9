"""Nothing is lost and reruns are reproducible: deterministic outputs, interrupted runs leave a
marked partial directory and no half-written file, and random valid crashes end cleanly."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

from footwell.cli.main import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_same_inputs_and_seed_give_bit_identical_outputs(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        assert main(["simulate", str(EXAMPLES / "NM.toml"), "--out", str(out), "--no-timing"]) == 0
    assert (a / "summary.json").read_bytes() == (b / "summary.json").read_bytes()
    assert (a / "timeseries.csv").read_bytes() == (b / "timeseries.csv").read_bytes()
    s = json.loads((a / "summary.json").read_text())
    assert s["seed"] == 2004 and s["footwell_version"] and s["solver"]["rtol"] > 0
    from footwell.model.model import KINDS

    assert set(s["provenance"]["sha256"]) == set(KINDS) and "knee" in KINDS and "restraints" in KINDS and s["result"]["wall_s"] is None


def test_an_interrupted_run_is_marked_and_leaves_no_partial_file(tmp_path):
    out = tmp_path / "run"
    p = subprocess.Popen([sys.executable, "-m", "footwell.cli.main", "reproduce", "--out", str(out), "--route", "annealing"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    marker = out / "RUN_INCOMPLETE"
    t0 = time.time()
    while not marker.exists() and time.time() - t0 < 60:
        time.sleep(0.1)
    time.sleep(1.5)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    assert "interrupted" in marker.read_text()
    assert not list(out.glob(".*partial*"))
    # refuses to write over the partial run unless asked
    assert main(["reproduce", "--out", str(out), "--quick"]) == 2


def test_random_valid_crashes_end_cleanly(model, tmp_path):
    from footwell.experiments.stress import stress

    report, _ = stress(model, tmp_path / "stress", count=6, seed=11, workers=2, progress=False)
    assert report["count"] == 6 and report["unclear"] == 0
    for c in report["cases"]:
        assert c["status"] == "success" and c["finite_outputs"] or (c["failure_time_s"] is not None and c["message"])
