"""Figures drawn in a forked second process (io.figures.draw_in_two_processes): the same files
as drawn in turn, errors raised here, and the fallbacks (one CPU; a second process that dies)."""

import os

import numpy as np
import pytest

from footwell.io import figures
from footwell.io.figures import SeriesOnly, draw_in_two_processes, time_history_figure

PARENT = os.getpid()


class _Result:
    def __init__(self, k):
        self.t = np.linspace(0.0, 0.3, 301)
        self.outputs = {"F_RF_N": 100.0 * k * np.sin(20 * self.t) ** 2, "F_AT_N": 50.0 * k * self.t, "other": self.t}


def _jobs(tmp_path, tag):
    results = {n: SeriesOnly(_Result(k), ("F_RF_N", "F_AT_N")) for k, n in enumerate(("NM", "MN", "MX"), start=1)}
    return [(time_history_figure, (results, s, "force (N)", f"figure {s}", tmp_path / f"{tag}_{s}.png", 0.064, {"MN": 80.0}), {})
            for s in ("F_RF_N", "F_AT_N")]


def _fail(path):
    raise ValueError(f"no figure at {path}")


def _die_if_forked(path):
    if os.getpid() != PARENT:
        os._exit(3)
    path.write_text("drawn here")


def test_series_only_keeps_the_named_outputs():
    s = SeriesOnly(_Result(1), ("F_AT_N", "missing"))
    assert list(s.outputs) == ["F_AT_N"] and s.t.shape == (301,)


def test_two_processes_draw_the_same_files_as_one(tmp_path):
    a, b = _jobs(tmp_path, "two")
    assert draw_in_two_processes([a], [b]) == "two processes"
    one = _jobs(tmp_path, "one")
    figures._draw_jobs(one)
    for s in ("F_RF_N", "F_AT_N"):
        assert (tmp_path / f"two_{s}.png").read_bytes() == (tmp_path / f"one_{s}.png").read_bytes()


def test_an_error_in_the_second_process_is_raised_here(tmp_path):
    with pytest.raises(ValueError, match="no figure at"):
        draw_in_two_processes([(_fail, (tmp_path / "x.png",), {})], _jobs(tmp_path, "here"))
    assert (tmp_path / "here_F_RF_N.png").exists()  # this process's figures are drawn regardless


def test_a_dead_second_process_has_its_figures_drawn_here(tmp_path):
    how = draw_in_two_processes([(_die_if_forked, (tmp_path / "late.txt",), {})], [])
    assert how == "one process: the second one died"
    assert (tmp_path / "late.txt").read_text() == "drawn here"


def test_one_cpu_draws_in_turn(tmp_path, monkeypatch):
    monkeypatch.setattr(os, "cpu_count", lambda: 1)
    a, b = _jobs(tmp_path, "cpu")
    assert draw_in_two_processes([a], [b]).startswith("one process")
    assert (tmp_path / "cpu_F_RF_N.png").exists() and (tmp_path / "cpu_F_AT_N.png").exists()
