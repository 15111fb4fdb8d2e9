"""The footwell model: validated parameter files, and overrides by dotted name.

A model is loaded from seven TOML files shipped in ``footwell/model/data`` (one per published
source; the seventh, ``restraints``, holds the restraint options beyond the paper, all off). A
user can point any of them at their own copy, or give a directory holding some of them under
the same names, and can override single values by name, e.g.
``muscles.vasti.fmax_N`` or ``contact.belts.lap.slack_m`` (kind, table path, key).
"""

from __future__ import annotations

import copy
import hashlib
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from footwell.errors import FootwellInputError, Problem, suggest
from footwell.io.validated_toml import load_validated, validate
from footwell.model.schema import DEFAULT_FILES, SPECS

KINDS = tuple(DEFAULT_FILES)


def default_file(kind: str) -> Path:
    """Path of the shipped parameter file of one kind."""
    return Path(str(resources.files("footwell.model") / "data" / DEFAULT_FILES[kind]))


@dataclass(frozen=True, eq=False)
class Model:
    """Validated parameters of one occupant in one vehicle, with provenance.

    ``params[kind]`` is the nested, validated content of the file of that kind; ``files`` and
    ``sha256`` say which file each kind came from and its hash; ``overrides`` lists the values
    changed by name after loading.
    """

    params: Mapping[str, dict]
    files: Mapping[str, str]
    sha256: Mapping[str, str]
    overrides: Mapping[str, Any] = field(default_factory=dict)

    def value(self, name: str) -> Any:
        """A parameter by dotted name, e.g. ``'muscles.vasti.fmax_N'``."""
        kind, table, key = split_name(name, self)
        node = self.params[kind]
        for part in table.split("."):
            node = node[part]
        return node[key]

    def with_overrides(self, overrides: Mapping[str, Any], where: str = "overrides") -> "Model":
        """A new model with values replaced by dotted name; every problem reported at once."""
        if not overrides:
            return self
        problems: list[Problem] = []
        params = copy.deepcopy(dict(self.params))
        touched: set[str] = set()
        for name, value in overrides.items():
            try:
                kind, table, key = split_name(name, self)
            except FootwellInputError as exc:
                problems.extend(Problem(where, p.message, key=name) for p in exc.problems)
                continue
            node = params[kind]
            for part in table.split("."):
                node = node[part]
            node[key] = list(value) if isinstance(value, tuple) else value
            touched.add(kind)
        if problems:
            raise FootwellInputError(problems)
        for kind in touched:
            clean, probs = validate(params[kind], SPECS[kind], f"{where} (applied to {self.files[kind]})")
            problems.extend(probs)
            params[kind] = clean
        if problems:
            raise FootwellInputError(problems)
        return Model(params, self.files, self.sha256, {**self.overrides, **dict(overrides)})

    def assumptions(self) -> list[tuple[str, str, str]]:
        """(kind, table, reason) for every table marked as an assumption."""
        out = []
        for kind in KINDS:
            for table in SPECS[kind].blocks:
                node = self.params[kind]
                for part in table.split("."):
                    node = node.get(part, {})
                if "assumption" in node:
                    out.append((kind, table, node["assumption"]))
        return out

    @cached_property
    def arrays(self):
        """The numeric arrays the compiled state derivative uses (see model/assembly.py)."""
        from footwell.model.assembly import assemble

        return assemble(self)

    def provenance(self) -> dict:
        """Which files (and their SHA-256) and which overrides made this model."""
        return {"files": dict(self.files), "sha256": dict(self.sha256), "overrides": {k: _jsonable(v) for k, v in self.overrides.items()}}

    def __getstate__(self):
        return {"params": self.params, "files": self.files, "sha256": self.sha256, "overrides": self.overrides}

    def __setstate__(self, state):
        for k, v in state.items():
            object.__setattr__(self, k, v)


def _jsonable(v):
    return list(v) if isinstance(v, tuple) else v


def split_name(name: str, model: Model | None = None) -> tuple[str, str, str]:
    """Split 'kind.table.path.key' and check that it names a parameter; suggestions if not."""
    parts = name.split(".")
    if len(parts) < 3:
        raise FootwellInputError([Problem("parameter name", f"{name!r} must be kind.table.key, e.g. 'muscles.vasti.fmax_N'", key=name)])
    kind = parts[0]
    if kind not in SPECS:
        raise FootwellInputError([Problem("parameter name", f"unknown kind {kind!r}.{suggest(kind, SPECS)}", key=name)])
    spec = SPECS[kind]
    key = parts[-1]
    table = ".".join(parts[1:-1])
    if table not in spec.blocks:
        raise FootwellInputError([Problem("parameter name", f"unknown table {table!r} in {kind}.{suggest(table, spec.blocks)}", key=name)])
    fields = spec.blocks[table].fields
    if key not in fields:
        raise FootwellInputError([Problem("parameter name", f"unknown key {key!r} in {kind}.{table}.{suggest(key, fields)}", key=name)])
    return kind, table, key


def parameter_names() -> list[str]:
    """Every parameter that can be overridden by name."""
    return [f"{kind}.{table}.{key}" for kind, spec in SPECS.items() for table, block in spec.blocks.items() for key in block.fields]


def load_model(
    param_dir: str | Path | None = None,
    files: Mapping[str, str | Path] | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> Model:
    """Load and validate the model.

    ``param_dir``: a directory whose files, under the default names, replace the shipped ones
    (files it does not hold fall back to the shipped ones). ``files``: explicit paths by kind
    (``body``, ``muscles``, ``passive``, ``contact``, ``vehicle``, ``pulse``, ``restraints``). ``overrides``:
    values by dotted name. All problems in all files are reported together.
    """
    chosen: dict[str, Path] = {kind: default_file(kind) for kind in KINDS}
    problems: list[Problem] = []
    if param_dir is not None:
        d = Path(param_dir)
        if not d.is_dir():
            raise FootwellInputError([Problem(str(d), "is not a directory of parameter files")])
        for kind, fname in DEFAULT_FILES.items():
            if (d / fname).is_file():
                chosen[kind] = d / fname
    for kind, path in (files or {}).items():
        if kind not in SPECS:
            problems.append(Problem("files", f"unknown parameter file kind {kind!r}.{suggest(kind, SPECS)}"))
            continue
        chosen[kind] = Path(path)
    params: dict[str, dict] = {}
    hashes: dict[str, str] = {}
    for kind, path in chosen.items():
        try:
            clean, text = load_validated(path, SPECS[kind])
        except FootwellInputError as exc:
            problems.extend(exc.problems)
            continue
        params[kind] = clean
        hashes[kind] = hashlib.sha256(text.encode("utf-8")).hexdigest()
    if problems:
        raise FootwellInputError(problems)
    model = Model(params, {k: str(v) for k, v in chosen.items()}, hashes)
    return model.with_overrides(overrides or {}) if overrides else model


__all__ = ["Model", "load_model", "parameter_names", "split_name", "default_file", "KINDS"]
