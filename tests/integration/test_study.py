"""The study engine on dask.distributed (issue 11): one small study run on one and on two
embedded workers, resumed after an interruption, and on a real `dask scheduler` with two
`dask worker` processes; the table is byte-identical in every case (with --no-timing)."""

import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from footwell.cli.main import main
from footwell.experiments.study import run_study
from footwell.io.study_file import load_study

STUDY = """
[study]
name = "engine-test"

[base]
crashes = ["MN", "brace"]

[base.custom.brace]
posture = "braking_optimum"
see_at_slack = true
activations = { all = 0.5 }

[base.solver]
output_interval_s = 0.0005

[base.pulse]
source = "analytic"
shape = "half_sine"
delta_v_km_per_h = 35.0
duration_s = 0.1

[factors.toepan]
target = "vehicle.toepan.angle_deg"
values = [44.0, 46.0]

[factors.delta_v]
target = "pulse.delta_v_km_per_h"
values = [30.0, 45.0]

[factors.triceps]
target = "activation.triceps_surae"
values = [0.2, 0.9]

[design]
kind = "grid"
seed = 5
"""


@pytest.fixture(scope="module")
def study_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("study")
    p = d / "engine.toml"
    p.write_text(STUDY)
    return p


@pytest.fixture(scope="module")
def two_workers(study_file, tmp_path_factory, model):
    out = tmp_path_factory.mktemp("runs") / "two"
    res = run_study(load_study(study_file, model), out, model, workers=2, record_timing=False, progress=False)
    return out, res


def test_a_study_runs_every_sample_and_crash(two_workers):
    out, res = two_workers
    df = res.frame
    assert len(df) == 8 * 2 and set(df["status"]) == {"success"} and res.status == "success"
    assert list(df.columns[:7]) == ["sample_id", "seed", "crash", "label", "toepan", "delta_v", "triceps"]
    # braking once per toepan angle (pulse and activation factors do not change it), the second warm-started
    assert df["braking_key"].nunique() == 2 and (df["braking_warm_start"] != "").sum() == 8
    assert len(list((out / "braking").glob("*.json"))) == 2
    brace = df[df["crash"] == "brace"]
    assert set(brace["crash_act_soleus"]) == {0.2, 0.9} and set(brace["crash_act_vasti"]) == {0.5}
    assert (df[df["crash"] == "MN"]["crash_act_vasti"] > 0.2).all()  # MN: the braking optimum's activations
    s = json.loads((out / "summary.json").read_text())
    assert s["counts_by_status"] == {"success": 16} and s["seeds"]["study"] == 5 and s["study"]["sha256"]
    assert s["outputs"]["brace.peak_F_AT_N"]["n"] == 8 and {"p05", "p50", "p95", "mean", "std"} <= set(s["outputs"]["brace.peak_F_AT_N"])
    assert s["timing"] is None and s["braking"]["optimisations"] == 2
    for f in ("fig_peak_distributions.png", "fig_sensitivity.png", "fig_scatter_MN.png", "fig_scatter_brace.png"):
        assert (out / f).stat().st_size > 5000, f
    meta = pq.read_schema(out / "samples.parquet").metadata
    assert meta[b"seed"] == b"5" and meta[b"study_sha256"].decode() == s["study"]["sha256"]


def test_one_worker_gives_the_same_table_byte_for_byte(study_file, two_workers, tmp_path, model):
    out2, _ = two_workers
    out1 = tmp_path / "one"
    run_study(load_study(study_file, model), out1, model, workers=1, record_timing=False, progress=False)
    assert (out1 / "samples.parquet").read_bytes() == (out2 / "samples.parquet").read_bytes()
    a = json.loads((out1 / "summary.json").read_text())
    b = json.loads((out2 / "summary.json").read_text())
    assert a == b


def test_an_interrupted_study_resumes_without_recomputing(study_file, two_workers, tmp_path, model):
    """The rows of samples 0-4 and their braking records are kept as an interrupted run leaves
    them (parts, no merged table); --resume computes only samples 5-7."""
    from footwell.experiments.study import table_schema, write_part

    full, _ = two_workers
    sf = load_study(study_file, model)
    part = tmp_path / "part"
    (part / "braking").mkdir(parents=True)
    rows = [r for r in pq.read_table(full / "samples.parquet").to_pylist() if r["sample_id"] < 5]
    write_part(part, rows, table_schema(sf), 0)
    for b in (full / "braking").glob("*.json"):
        shutil.copy(b, part / "braking" / b.name)
    shutil.copy(full / "study_run.json", part / "study_run.json")  # written when the run started
    (part / "RUN_INCOMPLETE").write_text("interrupted\n")
    res = run_study(sf, part, model, workers=2, resume=True, record_timing=False, progress=False)
    assert "(5 from an earlier run)" in res.message
    assert (part / "samples.parquet").read_bytes() == (full / "samples.parquet").read_bytes()
    assert not (part / "RUN_INCOMPLETE").exists()


def test_a_failed_sample_never_stops_the_study(study_file, tmp_path, model, capsys):
    """A penetration limit of 1 mm makes every crash 'fail' as non-physical: the study runs to
    the end, lists the failures and exits with code 3."""
    text = study_file.read_text().replace("[factors.toepan]", '[base.parameters]\n"contact.penetration_limits.foot_m" = 0.001\n\n[factors.toepan]')
    p = tmp_path / "failing.toml"
    p.write_text(text)
    code = main(["study", str(p), "--out", str(tmp_path / "out"), "--quiet", "--workers", "2"])
    out = capsys.readouterr().out
    assert code == 3 and "rows failed" in out and "penetration" in out
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["counts_by_status"] == {"failed": 16} and len(s["failures"]) == 16


def test_a_scheduler_that_does_not_answer_is_a_clear_error(study_file, tmp_path, capsys):
    t0 = time.perf_counter()
    code = main(["study", str(study_file), "--out", str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:9", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "no Dask scheduler answers at tcp://127.0.0.1:9" in err and len(err.strip().splitlines()) == 1
    assert time.perf_counter() - t0 < 30
    assert not (tmp_path / "o" / "RUN_INCOMPLETE").exists()


def test_a_real_dask_scheduler_and_two_workers(study_file, two_workers, tmp_path):
    """`dask scheduler` and two `dask worker` processes on localhost, the study through
    --scheduler: the same table as on the embedded cluster."""
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(sched_file)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        t0 = time.time()
        while not sched_file.exists() and time.time() - t0 < 60:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        for _ in range(2):
            procs.append(subprocess.Popen([sys.executable, "-m", "dask", "worker", address, "--nthreads", "1", "--nworkers", "1",
                                           "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client

        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=120)
        out = tmp_path / "remote"
        proc = subprocess.run([sys.executable, "-m", "footwell.cli.main", "study", str(study_file), "--out", str(out), "--scheduler", address,
                               "--no-timing", "--quiet"], capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr
        assert (out / "samples.parquet").read_bytes() == (two_workers[0] / "samples.parquet").read_bytes()
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


def test_overwrite_forgets_the_earlier_run(study_file, two_workers, tmp_path, model):
    """--overwrite into a folder of an earlier run gives this run's results: the earlier run's
    row parts (here with a peak changed to 1.0 N) and braking records (here with the vasti at
    0.99) are not read back, and its merged table is replaced."""
    from footwell.experiments.study import table_schema, write_part

    full, _ = two_workers
    sf = load_study(study_file, model)
    out = tmp_path / "again"
    (out / "braking").mkdir(parents=True)
    stale = pq.read_table(full / "samples.parquet").to_pylist()
    for r in stale:
        r["peak_F_AT_N"] = 1.0
    write_part(out, stale, table_schema(sf), 0)
    for b in (full / "braking").glob("*.json"):
        d = json.loads(b.read_text())
        d["activations"] = {**d["activations"], "vasti": 0.99}
        (out / "braking" / b.name).write_text(json.dumps(d))
    shutil.copy(full / "samples.parquet", out / "samples.parquet")
    run_study(sf, out, model, workers=2, overwrite=True, record_timing=False, progress=False)
    assert (out / "samples.parquet").read_bytes() == (full / "samples.parquet").read_bytes()
    assert sorted(p.name for p in (out / "parts").glob("*.parquet")) == ["part-00000.parquet"]
    for b in (out / "braking").glob("*.json"):
        assert json.loads(b.read_text())["activations"]["vasti"] < 0.5


def _interrupted_copy(full: Path, dest: Path, manifest: dict | None) -> Path:
    """An interrupted run's folder: the first part of the full run's rows, its braking records
    and (unless None) the given manifest."""
    from footwell.experiments.study import write_part

    (dest / "braking").mkdir(parents=True)
    table = pq.read_table(full / "samples.parquet")
    write_part(dest, [r for r in table.to_pylist() if r["sample_id"] < 3], table.schema, 0)
    for b in (full / "braking").glob("*.json"):
        shutil.copy(b, dest / "braking" / b.name)
    if manifest is not None:
        (dest / "study_run.json").write_text(json.dumps(manifest))
    (dest / "RUN_INCOMPLETE").write_text("interrupted\n")
    return dest


def test_the_run_manifest_says_what_made_the_run(two_workers, study_file, model):
    from footwell import __version__
    from footwell.io.output import package_sha256

    full, _ = two_workers
    m = json.loads((full / "study_run.json").read_text())
    assert m["footwell_version"] == __version__ and m["footwell_sha256"] == package_sha256() and len(m["footwell_sha256"]) == 64
    assert m["study_sha256"] == load_study(study_file, model).sha256
    assert m["model_sha256"] == model.provenance()["sha256"] and m["model_overrides"] == {}


@pytest.mark.parametrize("field, value, said", [
    ("study_sha256", "0" * 64, "different study file (SHA-256)"),
    ("footwell_sha256", "f" * 64, "different footwell code (SHA-256 of its sources)"),
    ("footwell_version", "0.0.1", "different footwell version"),
    ("model_overrides", {"muscles.vasti.fmax_N": 1.0}, "different model overrides"),
])
def test_resuming_a_run_made_by_something_else_is_a_clear_error(two_workers, study_file, tmp_path, capsys, field, value, said):
    """Before session 20 a resume read back rows and braking optima whatever had made them, so an
    edited study file or a new footwell mixed two runs' results in one table silently."""
    full, _ = two_workers
    manifest = json.loads((full / "study_run.json").read_text())
    manifest[field] = value
    out = _interrupted_copy(full, tmp_path / "run", manifest)
    before = sorted(p.name for p in out.rglob("*"))
    code = main(["study", str(study_file), "--out", str(out), "--resume", "--quiet", "--workers", "1"])
    err = capsys.readouterr().err
    assert code == 2 and "cannot resume" in err and said in err and "--overwrite" in err, err
    assert len(err.strip().splitlines()) == 1  # one line, no traceback
    assert sorted(p.name for p in out.rglob("*")) == before  # nothing touched
    assert not (out / "samples.parquet").exists()


def test_resuming_results_without_a_manifest_is_a_clear_error(two_workers, study_file, tmp_path, capsys):
    full, _ = two_workers
    out = _interrupted_copy(full, tmp_path / "old", None)
    code = main(["study", str(study_file), "--out", str(out), "--resume", "--quiet", "--workers", "1"])
    err = capsys.readouterr().err
    assert code == 2 and "no study_run.json" in err and "--overwrite" in err


def test_resume_of_an_empty_folder_starts_afresh(study_file, tmp_path, model):
    from footwell.experiments.study import check_resumable, run_manifest

    sf = load_study(study_file, model)
    (tmp_path / "empty").mkdir()
    check_resumable(tmp_path / "empty", run_manifest(sf, model))  # no rows, no manifest: nothing to mix
