"""Writing results without losing anything: atomic files, no silent overwrites.

Every output is written to a temporary file in the target directory and then renamed into
place (``os.replace`` is atomic on POSIX), so an interrupted run never leaves a half-written
file. A run refuses to write into a directory that holds an earlier run's outputs unless the
caller asks to overwrite.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Callable

from footwell.errors import FootwellInputError, Problem

MARKER = "RUN_INCOMPLETE"


def atomic_write(path: Path | str, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp_path)`` and rename the temporary file to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # the real suffix stays last, so writers that infer the format from the name still work
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".partial{path.suffix}", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_path, 0o666 & ~umask)  # mkstemp creates 0600; give outputs the usual mode
    try:
        write(tmp_path)
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()
    return path


def write_text(path: Path | str, text: str) -> Path:
    return atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))


def json_safe(obj):
    """Numpy scalars to Python numbers, tuples to lists, NaN and Inf to None (JSON has neither)."""
    import math

    import numpy as np

    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def write_json(path: Path | str, data) -> Path:
    return write_text(path, json.dumps(json_safe(data), indent=2, sort_keys=False, allow_nan=False) + "\n")


def save_figure(fig, path: Path | str, dpi: int = 130) -> Path:
    suffix = Path(path).suffix.lstrip(".") or "png"
    return atomic_write(path, lambda p: fig.savefig(p, dpi=dpi, format=suffix))


def check_writable(path: Path | str, overwrite: bool, option: str = "--out") -> Path:
    """Refuse an existing file, or a directory with earlier outputs, unless ``overwrite``."""
    path = Path(path)
    if path.exists() and not overwrite:
        if path.is_dir() and not any(path.iterdir()):
            return path
        what = "directory holds earlier outputs" if path.is_dir() else "file exists"
        raise FootwellInputError([Problem(f"option {option}", f"{path}: {what}; choose another path or pass --overwrite")])
    return path


#: run directories not yet completed (marked failed if the process is interrupted)
ACTIVE_RUNS: set = set()


class RunDirectory:
    """An output directory for one run: marked incomplete until :meth:`complete` is called."""

    def __init__(self, path: Path | str, overwrite: bool = False):
        self.path = check_writable(path, overwrite)
        self.path.mkdir(parents=True, exist_ok=True)
        write_text(self.path / MARKER, "This run did not finish; the files here are partial.\n")
        ACTIVE_RUNS.add(self)

    def file(self, name: str) -> Path:
        return self.path / name

    def complete(self) -> None:
        marker = self.path / MARKER
        if marker.exists():
            marker.unlink()
        ACTIVE_RUNS.discard(self)

    def mark_failed(self, reason: str) -> None:
        write_text(self.path / MARKER, f"This run did not finish: {reason}\nThe files here are partial.\n")
        ACTIVE_RUNS.discard(self)


def mark_active_runs_interrupted(reason: str) -> None:
    for run in list(ACTIVE_RUNS):
        try:
            run.mark_failed(reason)
        except OSError:
            pass


def without_timing(obj):
    """A copy of a summary with every wall-clock field set to None (bit-identical reruns)."""
    if isinstance(obj, dict):
        return {k: (None if k == "wall_s" else without_timing(v)) for k, v in obj.items()}
    if isinstance(obj, list):
        return [without_timing(v) for v in obj]
    return obj
