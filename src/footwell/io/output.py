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

from footwell.errors import FootwellInputError, FootwellOutputError, Problem

MARKER = "RUN_INCOMPLETE"


def _reason(exc: OSError) -> str:
    return exc.strerror or exc.__class__.__name__


def atomic_write(path: Path | str, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp_path)`` and rename the temporary file to ``path``. Any OSError (no
    permission, read-only or full file system) becomes a :class:`FootwellOutputError` naming
    the file; the temporary file is removed and an earlier file at ``path`` is left as it was."""
    path = Path(path)
    tmp_path = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # the real suffix stays last, so writers that infer the format from the name still work
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".partial{path.suffix}", dir=path.parent)
        os.close(fd)
        tmp_path = Path(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)  # mkstemp creates 0600; give outputs the usual mode
        write(tmp_path)
        os.replace(tmp_path, path)
    except OSError as exc:
        raise FootwellOutputError(f"cannot write {path}: {_reason(exc)}") from None
    finally:
        if tmp_path is not None and tmp_path.exists():
            tmp_path.unlink()
    return path


def package_sha256() -> str:
    """SHA-256 of footwell's own code and data: every .py and .toml file of the installed
    package, by relative path and content. Two runs with the same value ran the same model,
    solver settings and study engine (a version number alone does not change with the code)."""
    import hashlib

    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for f in sorted(list(root.rglob("*.py")) + list(root.rglob("*.toml"))):
        if "__pycache__" in f.parts:
            continue
        h.update(f.relative_to(root).as_posix().encode() + b"\0")
        h.update(f.read_bytes() + b"\0")
    return h.hexdigest()


def ensure_writable_directory(path: Path | str, option: str = "--out") -> Path:
    """Create ``path`` (and its parents) if needed and prove that a file can be written in it,
    before any work is done. Raises :class:`FootwellOutputError` with one line naming the
    option, the path and the reason: a file where a directory is wanted, no permission, a
    read-only or virtual file system (/proc, /sys)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise FootwellOutputError(f"option {option}: {path} is a file, not a directory; choose a directory path")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FootwellOutputError(f"option {option}: cannot create the directory {path}: {_reason(exc)}") from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".footwell-write-test.", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise FootwellOutputError(f"option {option}: cannot write into the directory {path}: {_reason(exc)}") from None
    return path


def write_text(path: Path | str, text: str) -> Path:
    return atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))


def csv_cell(v) -> str:
    """One CSV cell that plain readers take as it is: empty for None and non-finite numbers,
    9 significant digits for floats, and strings without the delimiter, quotes or line breaks
    (so no quoting is needed, and numpy.genfromtxt, which does not parse quotes, reads it)."""
    import math

    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.9g}" if math.isfinite(v) else ""
    if hasattr(v, "item") and not isinstance(v, str):  # numpy scalar
        return csv_cell(v.item())
    text = str(v)
    return text.replace(",", ";").replace('"', "'").replace("\r", " ").replace("\n", " ")


def write_csv(path: Path | str, columns, rows) -> Path:
    """A CSV file with one header row of ``columns`` (units in the names) and one line per row
    (a mapping by column name, or a sequence in column order); nothing else, so
    ``pandas.read_csv(path)`` and ``numpy.genfromtxt(path, delimiter=",", names=True)`` read it.
    Provenance belongs in the run's summary.json, never in comment lines."""
    columns = list(columns)
    lines = [",".join(csv_cell(c) for c in columns)]
    for row in rows:
        vals = [row.get(c) for c in columns] if isinstance(row, dict) else list(row)
        if len(vals) != len(columns):
            raise ValueError(f"row of {len(vals)} values for {len(columns)} columns")
        lines.append(",".join(csv_cell(v) for v in vals))
    return write_text(path, "\n".join(lines) + "\n")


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
    """An output file (e.g. a figure): refuse an existing file unless ``overwrite``, and a
    directory at that path; prove that its directory can be created and written."""
    path = Path(path)
    if path.is_dir():
        raise FootwellOutputError(f"option {option}: {path} is a directory; give a file name, e.g. {path / 'figure.png'}")
    if path.exists() and not overwrite:
        raise FootwellInputError([Problem(f"option {option}", f"{path}: file exists; choose another path or pass --overwrite")])
    ensure_writable_directory(path.parent if str(path.parent) else Path("."), option)
    return path


def check_output_directory(path: Path | str, overwrite: bool, option: str = "--out") -> Path:
    """An output directory: refuse one that holds earlier outputs unless ``overwrite``; create
    it and prove it writable (:func:`ensure_writable_directory`)."""
    path = Path(path)
    if path.is_dir() and not overwrite and any(path.iterdir()):
        raise FootwellInputError([Problem(f"option {option}", f"{path}: directory holds earlier outputs; choose another path or pass --overwrite")])
    return ensure_writable_directory(path, option)


#: run directories not yet completed (marked failed if the process is interrupted)
ACTIVE_RUNS: set = set()


class RunDirectory:
    """An output directory for one run: marked incomplete until :meth:`complete` is called."""

    def __init__(self, path: Path | str, overwrite: bool = False, option: str = "--out"):
        self.path = check_output_directory(path, overwrite, option)
        write_text(self.path / MARKER, "This run did not finish; the files here are partial.\n")
        ACTIVE_RUNS.add(self)

    @classmethod
    def reopen(cls, path: Path | str, option: str = "--out") -> "RunDirectory":
        """An existing run directory, continued (a resumed study): marked incomplete again."""
        self = cls.__new__(cls)
        self.path = ensure_writable_directory(path, option)
        write_text(self.path / MARKER, "This run did not finish; the files here are partial.\n")
        ACTIVE_RUNS.add(self)
        return self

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
        except (OSError, FootwellOutputError):
            pass


def without_timing(obj):
    """A copy of a summary with every wall-clock field set to None (bit-identical reruns)."""
    if isinstance(obj, dict):
        return {k: (None if k == "wall_s" else without_timing(v)) for k, v in obj.items()}
    if isinstance(obj, list):
        return [without_timing(v) for v in obj]
    return obj
