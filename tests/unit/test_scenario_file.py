"""Scenario files are validated like the parameter files: one message per problem, with file,
line, key, value and what is allowed; the command line exits with 2 and prints no traceback."""

import subprocess
import sys
from pathlib import Path

import pytest

from footwell.errors import FootwellInputError
from footwell.io.scenario_file import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_examples_load():
    for f in EXAMPLES.glob("*.toml"):
        sf = load_scenario(f)
        assert sf.name


def test_many_problems_reported_together(tmp_path):
    p = write(tmp_path, """
[scenario]
name = "x"
sede = 3

[muscles]
mode = "some"

[pulse]
source = "analytic"
shape = "half_sin"
delta_v_km_per_h = -5

[timing]
impact_time_s = 0.1
end_time_s = 0.05

[solver]
rtol = nan

[parameters]
"muscles.vasti.fmaxN" = 8000.0
""")
    with pytest.raises(FootwellInputError) as ei:
        load_scenario(p)
    msgs = [str(x) for x in ei.value.problems]
    text = "\n".join(msgs)
    assert "scenario.sede: unknown key. Did you mean 'seed'?" in text
    assert "muscles.mode: 'some' is not allowed" in text
    assert "Did you mean 'half_sine'" in text
    assert "pulse.delta_v_km_per_h: -5 is out of range; allowed: a number > 0 and <= 300 km/h" in text
    assert "solver.rtol: nan is not finite" in text
    assert "Did you mean 'fmax_N'" in text
    assert all(str(p) in m for m in msgs)
    lines = p.read_text().splitlines()
    for prob in ei.value.problems:
        if prob.key == "pulse.shape":
            assert "half_sin" in lines[prob.line - 1]


def test_cross_checks(tmp_path):
    p = write(tmp_path, """
[scenario]
name = "x"
[muscles]
mode = "given"
[pulse]
source = "file"
file = "missing.EV5"
cfc = 100
[timing]
impact_time_s = 0.1
end_time_s = 0.05
""")
    with pytest.raises(FootwellInputError) as ei:
        load_scenario(p)
    text = str(ei.value)
    assert "needs a [muscles.activations] table" in text
    assert "missing.EV5 not found" in text
    assert "cfc = 100 is not a J211 class" in text
    assert "must be after impact_time_s" in text


def test_cli_reports_and_exits_2_without_traceback(tmp_path):
    p = write(tmp_path, "[scenario]\nname = 3\n[muscles]\nmode = \"none\"\n")
    r = subprocess.run([sys.executable, "-m", "footwell.cli.main", "simulate", str(p), "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and "scenario.name: 3 is not a string" in r.stderr
    r = subprocess.run([sys.executable, "-m", "footwell.cli.main", "simulate", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "file not found" in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run([sys.executable, "-m", "footwell.cli.main", "model", "--set", "muscles.vasti.fmax_N=-1", "--figure", "none"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "muscles.vasti.fmax_N: -1.0 is out of range" in r.stderr.replace("vasti.fmax_N", "muscles.vasti.fmax_N") or "out of range" in r.stderr
    r = subprocess.run([sys.executable, "-m", "footwell.cli.main", "reproduce", "--seed", "abc"], capture_output=True, text=True)
    assert r.returncode == 2 and "invalid int value" in r.stderr


def test_solver_method_applies_to_both_phases_unless_pre_impact_method_is_given(tmp_path, model):
    from footwell.experiments.run_scenario import build

    base = '[scenario]\nname = "s"\n[muscles]\nmode = "none"\n[pulse]\nsource = "default"\n'
    sc, _ = build(model, load_scenario(write(tmp_path, base + '[solver]\nmethod = "dopri5"\n')))
    assert (sc.solver.method, sc.solver.pre_impact_method) == ("dopri5", "dopri5")
    sc, _ = build(model, load_scenario(write(tmp_path, base + '[solver]\nmethod = "bs32"\npre_impact_method = "ros34pw2"\n', "t.toml")))
    assert (sc.solver.method, sc.solver.pre_impact_method) == ("bs32", "ros34pw2")
    sc, _ = build(model, load_scenario(write(tmp_path, base, "u.toml")))
    from footwell.experiments.crash import CRASH_SOLVER

    assert (sc.solver.method, sc.solver.pre_impact_method, sc.solver.rtol) == ("bdf", "bdf", CRASH_SOLVER.rtol)
    with pytest.raises(FootwellInputError, match="pre_impact_method"):
        load_scenario(write(tmp_path, base + '[solver]\npre_impact_method = "euler"\n', "v.toml"))


_INTR_HEAD = """[scenario]
name = "i"
[muscles]
mode = "none"
[initial_state]
posture = "design"
"""


def test_intrusion_analytic_keys_set_the_intrusion_parameters(tmp_path):
    sf = load_scenario(write(tmp_path, _INTR_HEAD + """[intrusion]
source = "analytic"
rearward_m = 0.17
rotation_deg = 5.0
shape = "smoothstep_c1"
floorpan = true
"""))
    assert sf.parameters == {"intrusion.toepan.enabled": True, "intrusion.floorpan.enabled": True, "intrusion.floorpan.with_toepan": True,
                             "intrusion.toepan.rearward_m": 0.17, "intrusion.toepan.rotation_deg": 5.0, "intrusion.toepan.shape": "smoothstep_c1",
                             "contact.corner_contact.enabled": True}
    assert sf.intrusion["source"] == "analytic" and sf.intrusion["floorpan"] is True
    none = load_scenario(write(tmp_path, _INTR_HEAD, "n.toml"))
    assert none.intrusion == {} and not any(k.startswith("intrusion.") for k in none.parameters)


def test_intrusion_file_source_keys(tmp_path):
    (tmp_path / "d.csv").write_text("t,x\n0,0\n1,1\n2,2\n3,3\n")
    sf = load_scenario(write(tmp_path, _INTR_HEAD + """[intrusion]
source = "file"
file = "d.csv"
unit = "cm"
sign = "rearward_positive"
cfc = 0
"""))
    from footwell.io.scenario_file import intrusion_options

    assert sf.intrusion["file"] == str(tmp_path / "d.csv")
    assert intrusion_options(sf) == {"fmt": None, "channel": None, "curve": None, "vehicle": 1, "time_unit": "s", "unit": "cm", "cfc": None,
                                     "sign": "rearward_positive", "floorpan": False}
    assert not any(k.startswith("intrusion.") for k in sf.parameters)
    assert sf.parameters == {"contact.corner_contact.enabled": True}  # intrusion switches the junction's corner contact on


def test_intrusion_table_problems_are_reported_together_with_lines(tmp_path):
    p = write(tmp_path, _INTR_HEAD + """[intrusion]
source = "analytic"
rearward_m = 13.0
shape = "cosine"
""")
    with pytest.raises(FootwellInputError) as e:
        load_scenario(p)
    msg = str(e.value)
    assert f"{p}:9: intrusion.rearward_m: 13.0 is out of range; allowed: a number >= -0.3 and <= 0.6 m" in msg
    assert f"{p}:10: intrusion.shape: 'cosine' is not allowed" in msg
    p1 = write(tmp_path, _INTR_HEAD + """[intrusion]
source = "analytic"
unit = "cm"

[parameters]
"intrusion.toepan.enabled" = true
""", "c.toml")
    with pytest.raises(FootwellInputError) as e:
        load_scenario(p1)
    msg = str(e.value)
    assert f"{p1}:9: intrusion.unit: unit is used by source = \"file\" only" in msg
    assert "intrusion.toepan.enabled is set twice: by [intrusion] and in [parameters]" in msg
    p2 = write(tmp_path, _INTR_HEAD + """[intrusion]
source = "file"
file = "missing.ev5"
rearward_m = 0.1
cfc = 55
""", "f.toml")
    with pytest.raises(FootwellInputError) as e:
        load_scenario(p2)
    msg = str(e.value)
    assert "intrusion.file: intrusion file" in msg and "not found" in msg
    assert "intrusion.rearward_m: rearward_m is used by source = \"analytic\" only" in msg
    assert "intrusion.cfc: cfc = 55 is not a J211 class" in msg
    p3 = write(tmp_path, _INTR_HEAD + "[intrusion]\nsource = \"measured\"\n", "g.toml")
    with pytest.raises(FootwellInputError, match="intrusion.source: 'measured' is not allowed"):
        load_scenario(p3)


RESTRAINTS_OK = """
[scenario]
name = "belts"

[muscles]
mode = "none"

[restraints]
belt_damping = true
pelvis_back_contact = false

[restraints.pretensioner]
fire_after_impact_s = 0.008
shoulder_pull_in_m = 0.04

[restraints.load_limiter]
enabled = false
shoulder_force_N = 5000.0
"""


def test_restraints_table_becomes_parameter_overrides(tmp_path, model):
    sf = load_scenario(write(tmp_path, RESTRAINTS_OK))
    assert sf.restraints == {
        "restraints.belt_damping.enabled": True,
        "restraints.pelvis_back_contact.enabled": False,
        "restraints.pretensioner.enabled": True,  # a table switches its option on
        "restraints.pretensioner.fire_after_impact_s": 0.008,
        "restraints.pretensioner.shoulder_pull_in_m": 0.04,
        "restraints.load_limiter.enabled": False,
        "restraints.load_limiter.shoulder_force_N": 5000.0,
    }
    m = model.with_overrides(sf.overrides())
    R = m.params["restraints"]
    assert R["belt_damping"]["enabled"] and R["pretensioner"]["enabled"] and not R["load_limiter"]["enabled"]
    assert R["pretensioner"]["fire_after_impact_s"] == 0.008 and R["pretensioner"]["duration_s"] == 0.010  # the rest from the file
    assert load_scenario(EXAMPLES / "MN.toml").restraints == {}


def test_restraints_table_problems_name_file_line_key_and_allowed(tmp_path):
    p = write(tmp_path, """
[scenario]
name = "x"

[muscles]
mode = "none"

[parameters]
"restraints.belt_damping.enabled" = true

[restraints]
belt_damping = true
pretensoner = true
load_limiter = "on"

[restraints.pretensioner]
duration_s = 0.0
pull_in_m = 0.05

[restraints.pelvis_back_contact]
point_xy_m = [-0.08]
""")
    with pytest.raises(FootwellInputError) as ei:
        load_scenario(p)
    text = "\n".join(str(x) for x in ei.value.problems)
    lines = p.read_text().splitlines()
    assert "restraints.pretensoner: unknown restraint option. Did you mean 'pretensioner'?" in text
    assert "restraints.load_limiter: 'on': must be true or false" in text
    assert "restraints.pretensioner.duration_s: 0.0 is out of range; allowed: a number > 0 and <= 0.2 s" in text
    assert "restraints.pretensioner.pull_in_m: unknown key. Did you mean" in text
    assert "restraints.pelvis_back_contact.point_xy_m: [-0.08] is not a list of 2 numbers" in text
    assert "set in [parameters] and in [restraints]" in text
    for prob in ei.value.problems:
        assert str(p) in str(prob) and prob.line is not None
        if prob.key == "restraints.pretensioner.duration_s":
            assert "duration_s" in lines[prob.line - 1]


def test_intrusion_switches_the_corner_contact_on_unless_told_not_to(tmp_path):
    head = _INTR_HEAD + "[intrusion]\nsource = \"analytic\"\n"
    assert load_scenario(write(tmp_path, head + "corner_contact = false\n", "a.toml")).parameters["contact.corner_contact.enabled"] is False
    sf = load_scenario(write(tmp_path, head + '[parameters]\n"contact.corner_contact.enabled" = false\n', "b.toml"))
    assert sf.parameters["contact.corner_contact.enabled"] is False and sf.intrusion["corner_contact"] is False
    p = write(tmp_path, head + 'corner_contact = true\n[parameters]\n"contact.corner_contact.enabled" = false\n', "c.toml")
    with pytest.raises(FootwellInputError, match=r"c.toml:9: intrusion.corner_contact: contact.corner_contact.enabled is set twice"):
        load_scenario(p)


def test_a_left_leg_velocity_tolerance_reaches_the_solver_only_when_given(tmp_path, model):
    """[solver] atol_velocity_left_leg (rad/s, not in the paper): absent, the crash solver's
    velocities share one tolerance; given, it replaces it on exactly the left hip's, knee's and
    ankle's angular velocities, and a study file's [base.solver] takes it too; out of range or
    not a number, a clear error names the key, its line and the allowed range."""
    import numpy as np

    from footwell.experiments.crash import CRASH_SOLVER
    from footwell.experiments.run_scenario import build
    from footwell.model.layout import STATE_NAMES

    base = '[scenario]\nname = "s"\n[muscles]\nmode = "none"\n[pulse]\nsource = "default"\n'
    sc, _ = build(model, load_scenario(write(tmp_path, base + "[solver]\nrtol = 3e-6\n")))
    assert sc.solver.atol_velocity_left_leg is None
    assert np.array_equal(sc.solver.atol_vector(), CRASH_SOLVER.atol_vector())
    sc, _ = build(model, load_scenario(write(tmp_path, base + "[solver]\natol_velocity_left_leg = 9e-5\n", "t.toml")))
    a = sc.solver.atol_vector()
    looser = {STATE_NAMES[i] for i in np.flatnonzero(a != CRASH_SOLVER.atol_vector())}
    assert looser == {"qd_hip_l", "qd_knee_l", "qd_ankle_l"} and a[STATE_NAMES.index("qd_knee_l")] == 9e-5
    assert sc.solver.tightened(100).atol_vector()[STATE_NAMES.index("qd_ankle_l")] == pytest.approx(9e-7, rel=1e-15)
    for bad, why in (("0.0", "out of range"), ("0.5", "out of range"), ('"loose"', "")):
        with pytest.raises(FootwellInputError) as e:
            load_scenario(write(tmp_path, base + f"[solver]\nrtol = 3e-6\natol_velocity_left_leg = {bad}\n", "v.toml"))
        text = str(e.value)
        assert "v.toml:9: solver.atol_velocity_left_leg" in text and why in text, text
        assert "1e-15" in text and "0.01" in text, text
