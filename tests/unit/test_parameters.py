"""Parameter files: defaults load, every problem is reported with file, line, key and allowed
values, unknown names get suggestions, users can load their own copies and override by name."""

import pickle
import shutil

import pytest

from footwell.errors import FootwellInputError
from footwell.model.model import default_file, load_model, parameter_names
from footwell.model.schema import MUSCLE_NAMES, SPECS


def test_defaults_load_and_cite_every_block(model):
    for kind, spec in SPECS.items():
        for table in spec.blocks:
            node = model.params[kind]
            for part in table.split("."):
                node = node[part]
            assert node["source"].strip(), (kind, table)
    assert model.params["body"]["body"]["mass_kg"] == 76.6
    assert model.params["body"]["body"]["height_m"] == 1.75
    assert {m for m in MUSCLE_NAMES} <= set(model.params["muscles"])


def test_paper_table_1_values(model):
    m = model.params["muscles"]
    table1 = {
        "glutei": (1705, 0.200, 0.157, 0.625, 0.271, -0.062, 0, 0),
        "hamstrings": (1770, 0.104, 0.334, 1.197, 0.383, -0.072, -0.034, 0),
        "rectus_femoris": (663, 0.081, 0.398, 1.443, 0.474, 0.034, 0.050, 0),
        "vasti": (7403, 0.093, 0.223, 0.627, 0.271, 0, 0.042, 0),
        "gastrocnemius": (1639, 0.055, 0.420, 0.888, 0.404, 0, -0.02, -0.053),
        "soleus": (3883, 0.055, 0.245, 1.039, 0.201, 0, 0, -0.053),
    }
    keys = ("fmax_N", "lceopt_m", "lslack_m", "width", "lmuscle_m", "moment_arm_hip_m", "moment_arm_knee_m", "moment_arm_ankle_m")
    for name, row in table1.items():
        assert tuple(m[name][k] for k in keys) == pytest.approx(row, abs=0)


def test_assumptions_are_marked(model):
    tables = {(k, t) for k, t, _ in model.assumptions()}
    for must in [("vehicle", "toepan"), ("pulse", "pulse"), ("contact", "foot_contact_points"), ("contact", "belts.lap"), ("muscles", "length_reference")]:
        assert must in tables
    assert ("muscles", "vasti") not in tables  # paper values are not assumptions


def _copy(tmp_path, kind):
    dst = tmp_path / default_file(kind).name
    shutil.copy(default_file(kind), dst)
    return dst


def test_all_problems_reported_together_with_lines(tmp_path):
    f = _copy(tmp_path, "muscles")
    text = f.read_text()
    text = text.replace("fmax_N = 7403.0", "fmax_N = -7403.0")
    text = text.replace("hill_a = 0.25", "hill_aa = 0.25")
    text = text.replace("width = 0.888", 'width = "wide"')
    text = text.replace("gmax = 1.5", "gmax = nan")
    f.write_text(text)
    with pytest.raises(FootwellInputError) as ei:
        load_model(files={"muscles": f})
    msg = str(ei.value)
    probs = ei.value.problems
    assert len(probs) >= 5  # negative, unknown, missing hill_a, not a number, NaN
    lines = text.splitlines()
    by_key = {p.key: p for p in probs}
    p = by_key["vasti.fmax_N"]
    assert "out of range" in p.message and ">= 0 and <= 20000 N" in p.message and p.line and "7403" in lines[p.line - 1]
    assert "Did you mean 'hill_a'" in by_key["force_velocity.hill_aa"].message
    assert "missing key" in by_key["force_velocity.hill_a"].message
    assert "not a number" in by_key["gastrocnemius.width"].message
    assert "not finite" in by_key["force_velocity.gmax"].message
    assert str(f) in msg


def test_unknown_table_and_syntax_and_encoding_errors(tmp_path):
    f = _copy(tmp_path, "contact")
    f.write_text(f.read_text().replace("[friction]", "[fricton]"))
    with pytest.raises(FootwellInputError) as ei:
        load_model(files={"contact": f})
    assert any("unknown table [fricton]" in p.message and "friction" in p.message for p in ei.value.problems)
    assert any(p.key == "friction" or "missing table [friction]" in p.message for p in ei.value.problems)

    g = tmp_path / "bad.toml"
    g.write_text("[body]\nmass_kg = = 3\n")
    with pytest.raises(FootwellInputError) as ei:
        load_model(files={"body": g})
    assert ei.value.problems[0].line == 2 and "not valid TOML" in ei.value.problems[0].message

    h = tmp_path / "latin1.toml"
    h.write_bytes("[body]\nsource = 'M\xfcller'\n".encode("latin-1"))
    with pytest.raises(FootwellInputError) as ei:
        load_model(files={"body": h})
    assert "not UTF-8" in ei.value.problems[0].message


def test_missing_file_and_unknown_kind(tmp_path):
    with pytest.raises(FootwellInputError) as ei:
        load_model(files={"body": tmp_path / "nope.toml", "muscle": tmp_path / "x.toml"})
    msgs = " ".join(p.message for p in ei.value.problems)
    assert "file not found" in msgs and "Did you mean 'muscles'" in msgs


def test_cross_field_check(tmp_path):
    f = _copy(tmp_path, "body")
    f.write_text(f.read_text().replace("mass_fraction = 0.678", "mass_fraction = 0.778"))
    with pytest.raises(FootwellInputError) as ei:
        load_model(files={"body": f})
    assert "sum to 1.1000" in str(ei.value)


def test_user_directory_and_overrides(tmp_path):
    f = _copy(tmp_path, "muscles")
    f.write_text(f.read_text().replace("fmax_N = 7403.0", "fmax_N = 8000.0"))
    m = load_model(param_dir=tmp_path)
    assert m.value("muscles.vasti.fmax_N") == 8000.0
    assert m.files["muscles"] == str(f) and m.files["body"] == str(default_file("body"))
    m2 = m.with_overrides({"muscles.vasti.fmax_N": 9000.0, "contact.belts.lap.slack_m": 0.02})
    assert m2.value("muscles.vasti.fmax_N") == 9000.0 and m2.value("contact.belts.lap.slack_m") == 0.02
    assert m.value("muscles.vasti.fmax_N") == 8000.0  # the original is unchanged
    with pytest.raises(FootwellInputError) as ei:
        m.with_overrides({"muscles.vasti.fmaxN": 1.0, "muscles.vasti.width": -1.0, "musles.x.y": 1})
    msgs = [str(p) for p in ei.value.problems]
    assert any("Did you mean 'fmax_N'" in s for s in msgs)
    assert any("Did you mean 'muscles'" in s for s in msgs)
    with pytest.raises(FootwellInputError) as ei:
        m.with_overrides({"muscles.vasti.width": -1.0})
    assert "out of range" in str(ei.value)
    assert "muscles.vasti.fmax_N" in parameter_names()


def test_model_pickles_with_provenance(model):
    m2 = pickle.loads(pickle.dumps(model))
    assert m2.params == model.params and m2.sha256 == model.sha256
    assert len(model.sha256["muscles"]) == 64
    assert m2.arrays.seg_mass.sum() == pytest.approx(76.6)
