"""A cold start compiled in two processes (footwell/numerics/compile_ahead.py).

The second process compiles for the types it computes itself; they must be the ones a
simulation then asks for, or its work is wasted (the run would still be right, compiling again).
The end-to-end run, in fresh processes with an empty cache, is in
tests/integration/test_compile_ahead_cold.py.
"""

import os
import sys

import pytest

from footwell.numerics import compile_ahead as ca
from footwell.numerics import integrators as integ
from footwell.numerics.jacobian import jacobian_of_evaluated
from footwell.numerics.rhs import outputs_into_kernel
from footwell.physics.vehicle_pulse import analytic_pulse
from footwell.simulation import Scenario, simulate


def test_the_types_compiled_ahead_are_the_ones_simulations_use(model):
    """A crash simulation (method bdf, outputs in the pipeline) compiles or loads only the
    signatures compile_ahead compiles."""
    from footwell.numerics.kernel_pointers import jacobian_pointer, types_of

    problem = ca._default_problem()
    expected = {integ.bdf_resume_kernel: ca._bdf_signature(*problem),
                outputs_into_kernel: ca._outputs_signature(problem[0], problem[3], problem[2]),
                jacobian_of_evaluated: jacobian_pointer(*types_of(problem[0].arrays, problem[3])).signature().args}
    before = {d: set(d.overloads) for d in expected}
    sc = Scenario(activations={"vasti": 0.3}, pulse=analytic_pulse("half_sine", 0.1, delta_v_m_per_s=9.7), impact_time_s=0.01,
                  end_time_s=1.2)  # >= OutputPipeline.MIN_ROWS output rows
    assert simulate(model, sc).success
    for d, sig in expected.items():
        assert sig in d.overloads, d.py_func.__qualname__
        assert set(d.overloads) - before[d] <= {sig}, d.py_func.__qualname__


def _fake_cache(folder, base, n_data):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{base}.nbi").write_bytes(b"index of " + base.encode())
    for i in range(1, n_data + 1):
        (folder / f"{base}.{i}.nbc").write_bytes(b"data %d" % i)


def test_adopting_copies_only_kernels_this_cache_lacks(tmp_path, monkeypatch):
    kernels = ca._second_kernels()
    here = tmp_path / "here"
    there = tmp_path / "there"
    files = {}
    for d in kernels:
        base = d.py_func.__qualname__ + "-1.py311"
        _fake_cache(there, base, 2)
        files[d.py_func.__qualname__] = {"index": str(there / f"{base}.nbi"),
                                         "data": [str(there / f"{base}.{i}.nbc") for i in (1, 2)]}
    _fake_cache(here, "bdf_resume_kernel-1.py311", 1)  # this process has its own: kept
    (here / "bdf_resume_kernel-1.py311.nbi").write_bytes(b"mine")

    def cache_files(d):
        index = here / (d.py_func.__qualname__ + "-1.py311.nbi")
        return index, sorted(here.glob(index.name[:-4] + ".*.nbc"))

    monkeypatch.setattr(ca, "_cache_files", cache_files)
    assert ca._adopt(files) == 1
    assert (here / "jacobian_of_evaluated-1.py311.nbi").read_bytes() == b"index of jacobian_of_evaluated-1.py311"
    assert (here / "jacobian_of_evaluated-1.py311.2.nbc").read_bytes() == b"data 2"
    assert (here / "bdf_resume_kernel-1.py311.nbi").read_bytes() == b"mine"
    assert not list(here.glob("*.tmp"))
    assert ca._adopt(files) == 0  # all present now


def test_switched_off_or_cached_starts_nothing(monkeypatch):
    monkeypatch.setenv(ca.ENV_SWITCH, "0")
    assert ca.compile_in_two_processes() == "off"
    monkeypatch.setenv(ca.ENV_SWITCH, "1")
    monkeypatch.setattr(ca, "_second_half_cached", lambda: True)
    monkeypatch.setattr(ca.subprocess, "Popen", lambda *a, **k: pytest.fail("started a process"))
    assert ca.compile_in_two_processes() == "cached"


def test_a_failed_second_process_leaves_this_one_to_compile_alone(monkeypatch):
    monkeypatch.setenv(ca.ENV_SWITCH, "1")
    monkeypatch.setattr(ca, "_second_half_cached", lambda: False)
    monkeypatch.setattr(ca, "compile_first_half", lambda problem=None: None)
    real = ca.subprocess.Popen
    monkeypatch.setattr(ca.subprocess, "Popen",
                        lambda cmd, **k: real([sys.executable, "-c", "import sys; sys.exit('no compiler here')"], **k))
    status = ca.compile_in_two_processes()
    assert status.startswith("alone: the second process failed") and "no compiler here" in status


def test_the_waiting_work_runs_after_this_share_and_before_the_wait(monkeypatch):
    monkeypatch.setenv(ca.ENV_SWITCH, "1")
    monkeypatch.setattr(ca, "_second_half_cached", lambda: False)
    done = []
    monkeypatch.setattr(ca, "compile_first_half", lambda problem=None: done.append("this share"))
    real = ca.subprocess.Popen

    def child(cmd, **k):
        done.append("started")
        p = real([sys.executable, "-c", "import sys; sys.exit('stop')"], **k)
        wait = p.communicate
        p.communicate = lambda **kw: (done.append("waited"), wait(**kw))[1]
        return p

    monkeypatch.setattr(ca.subprocess, "Popen", child)
    ca.compile_in_two_processes(while_waiting=lambda: done.append("imports"))
    assert done == ["started", "this share", "imports", "waited"]


def test_the_second_process_refuses_a_shared_cache(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "elsewhere"))
    assert ca.main(["--into", str(tmp_path / "private")]) == 2
    assert "NUMBA_CACHE_DIR must be the --into folder" in capsys.readouterr().err


def test_a_second_process_started_early_is_stopped_when_the_cache_is_warm(monkeypatch):
    monkeypatch.setenv(ca.ENV_SWITCH, "1")
    real = ca.subprocess.Popen
    started = []

    def child(cmd, **k):
        p = real([sys.executable, "-c", "import time; time.sleep(60)"], **k)
        started.append(p)
        return p

    monkeypatch.setattr(ca.subprocess, "Popen", child)
    second = ca.SecondProcess()
    folder = second._tmp.name
    monkeypatch.setattr(ca, "_second_half_cached", lambda: True)
    monkeypatch.setattr(ca, "compile_first_half", lambda problem=None: pytest.fail("compiled with a warm cache"))
    assert ca.compile_in_two_processes(second=second) == "cached"
    assert started[0].poll() is not None  # stopped, not left running
    assert not os.path.exists(folder)


def test_a_second_process_is_stopped_when_the_caller_fails_first(monkeypatch):
    monkeypatch.setenv(ca.ENV_SWITCH, "1")
    real = ca.subprocess.Popen
    monkeypatch.setattr(ca.subprocess, "Popen", lambda cmd, **k: real([sys.executable, "-c", "import time; time.sleep(60)"], **k))
    second = ca.SecondProcess()
    child, folder = second._child, second._tmp.name
    second.close()  # what the command line's finally does after, say, a bad parameter file
    assert child.poll() is not None and not os.path.exists(folder)
    monkeypatch.setenv(ca.ENV_SWITCH, "0")
    assert ca.SecondProcess().status == "off"


def test_commands_on_workers_compile_ahead_only_for_the_embedded_cluster(tmp_path, monkeypatch):
    """study, sensitivity, stress and reproduce --uncertainty compile a cold start's kernels in
    this process and a second one before an embedded cluster starts (its workers then load them
    from the shared cache), not for a scheduler given by address (other machines, other caches);
    a taken output directory is refused before any compiling."""
    import argparse
    import contextlib
    import inspect

    from footwell.cli import main as cli
    from footwell.errors import FootwellInputError

    entered = []

    @contextlib.contextmanager
    def recording():
        entered.append("enter")
        yield
        entered.append("compile")

    monkeypatch.setattr(cli, "_compiling_ahead", recording)
    with cli._compiling_ahead_for_workers(argparse.Namespace(scheduler="tcp://elsewhere:8786", out=tmp_path / "a", overwrite=False)):
        pass
    assert entered == []
    with cli._compiling_ahead_for_workers(argparse.Namespace(scheduler=None, out=tmp_path / "b", overwrite=False)):
        pass
    assert entered == ["enter", "compile"] and (tmp_path / "b").is_dir()
    taken = tmp_path / "c"
    taken.mkdir()
    (taken / "samples.parquet").write_text("earlier")
    entered.clear()
    with pytest.raises(FootwellInputError, match="earlier outputs"):
        with cli._compiling_ahead_for_workers(argparse.Namespace(scheduler=None, out=taken, overwrite=False, resume=False)):
            pass
    assert entered == ["enter"]  # refused before the compiling
    for name in ("cmd_study", "cmd_sensitivity", "cmd_stress", "_reproduce_uncertainty"):
        assert "_compiling_ahead_for_workers(args)" in inspect.getsource(getattr(cli, name)), name
