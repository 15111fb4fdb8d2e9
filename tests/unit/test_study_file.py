"""Study files (io/study_file.py): what loads, and every mistake one clear message with file,
line, key and what is allowed (issue 11, section 4)."""

from pathlib import Path

import pytest

from footwell.cli.main import main
from footwell.errors import FootwellInputError
from footwell.io.study_file import load_study

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "studies"

GOOD = """
[study]
name = "t"

[base]
crashes = ["NM", "MN", "brace"]

[base.custom.brace]
posture = "braking_optimum"
activations = { all = 0.2 }

[factors.toepan]
target = "vehicle.toepan.angle_deg"
distribution = "uniform"
low = 40.0
high = 50.0

[factors.brace_level]
target = "activation.triceps_surae"
values = [0.0, 0.5, 1.0]

[design]
kind = "monte_carlo"
samples = 4
seed = 3
"""


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def problems(tmp_path, text, model):
    with pytest.raises(FootwellInputError) as exc:
        load_study(write(tmp_path, text), model)
    return exc.value.problems, str(exc.value)


def test_a_good_study_loads(tmp_path, model):
    sf = load_study(write(tmp_path, GOOD), model)
    assert sf.crashes == ("NM", "MN", "brace") and sf.n_samples == 4
    assert sf.custom["brace"].activations["soleus"] == 0.2
    assert [f.name for f in sf.factors] == ["toepan", "brace_level"] and sf.factors[0].base["vehicle.toepan.angle_deg"] == 45.0


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.stem)
def test_every_shipped_study_loads(path, model):
    assert load_study(path, model).n_samples >= 1


def test_the_packaged_paper_uncertainty_study_is_the_example():
    from footwell.experiments.uncertainty import STUDY_FILE

    assert STUDY_FILE.read_bytes() == (EXAMPLES / "paper_uncertainty.toml").read_bytes()


def test_unknown_factor_names_get_suggestions(tmp_path, model):
    bad = GOOD.replace("vehicle.toepan.angle_deg", "vehicle.toepan.angle_dg")
    probs, text = problems(tmp_path, bad, model)
    line = bad.splitlines().index('target = "vehicle.toepan.angle_dg"') + 1
    assert len(probs) == 1 and "Did you mean 'angle_deg'" in text and probs[0].line == line
    probs, text = problems(tmp_path, GOOD.replace("activation.triceps_surae", "activation.triceps"), model)
    assert "triceps_surae" in text
    probs, text = problems(tmp_path, GOOD.replace('target = "vehicle.toepan.angle_deg"', 'target = "pulse.delta_v_kmh"'), model)
    assert "delta_v_km_per_h" in text


@pytest.mark.parametrize("bad,expect", [
    (("low = 40.0", "low = 55.0"), "low = 55.0 must be below high = 50.0"),
    (('distribution = "uniform"\nlow = 40.0\nhigh = 50.0', 'distribution = "normal"\nmean = 45.0\nsd = -1.0'), "sd = -1.0 must be positive"),
    (('distribution = "uniform"\nlow = 40.0\nhigh = 50.0', 'distribution = "choice"\nvalues = [40.0, 45.0]\nweights = [0.5, 0.6]'), "must sum to 1"),
    (('distribution = "uniform"\nlow = 40.0\nhigh = 50.0', 'distribution = "lognormal"\nmedian = 45.0\nsigma_log = 0.0'), "sigma_log = 0.0 must be positive"),
    (("high = 50.0", "high = 500.0"), "out of range"),
    (('distribution = "uniform"', 'distribution = "unifrom"'), "Did you mean 'uniform'"),
    (("samples = 4", "samples = 0"), "needs samples"),
])
def test_impossible_distributions_are_refused(tmp_path, model, bad, expect):
    probs, text = problems(tmp_path, GOOD.replace(*bad), model)
    assert expect in text, text


def test_a_mixture_needs_weights_that_sum_to_one(tmp_path, model):
    text = GOOD.replace('''[factors.toepan]
target = "vehicle.toepan.angle_deg"
distribution = "uniform"
low = 40.0
high = 50.0''', '''[factors.toepan]
target = "vehicle.toepan.angle_deg"
distribution = "mixture"
[[factors.toepan.components]]
weight = 0.7
distribution = "uniform"
low = 40.0
high = 42.0
[[factors.toepan.components]]
weight = 0.7
distribution = "uniform"
low = 48.0
high = 50.0''')
    probs, msg = problems(tmp_path, text, model)
    assert "sum to 1.4" in msg


def test_factors_that_no_crash_can_feel_are_refused(tmp_path, model):
    probs, text = problems(tmp_path, GOOD.replace("vehicle.toepan.angle_deg", "body.outline.head_radius_fraction").replace("low = 40.0", "low = 0.05")
                           .replace("high = 50.0", "high = 0.06"), model)
    assert "only changes how the body is drawn" in text
    no_custom = GOOD.replace('crashes = ["NM", "MN", "brace"]', 'crashes = ["NM", "MN"]').replace("[base.custom.brace]\nposture = \"braking_optimum\"\nactivations = { all = 0.2 }\n", "")
    probs, text = problems(tmp_path, no_custom, model)
    assert "no crash of this study takes factor activations" in text
    file_pulse = GOOD.replace("[factors.toepan]", '[base.pulse]\nsource = "file"\nfile = "x.csv"\n\n[factors.toepan]').replace("vehicle.toepan.angle_deg", "pulse.duration_s").replace(
        "low = 40.0", "low = 0.08").replace("high = 50.0", "high = 0.1")
    write(tmp_path, "0,0\n1,1\n", "x.csv")
    probs, text = problems(tmp_path, file_pulse, model)
    assert "base pulse is a test file" in text


def test_sobol_needs_a_power_of_two(tmp_path, model):
    probs, text = problems(tmp_path, GOOD.replace('kind = "monte_carlo"\nsamples = 4', 'kind = "sobol"\nsamples = 12'), model)
    assert "power of 2" in text and "16" in text


def test_every_problem_at_once_and_exit_code_2_from_the_command_line(tmp_path, model, capsys):
    text = GOOD.replace("low = 40.0", "low = 60.0").replace("activation.triceps_surae", "activation.tricep").replace('kind = "monte_carlo"', 'kind = "montecarlo"')
    p = write(tmp_path, text)
    code = main(["study", str(p), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert "3 problems" in err and "low = 60.0" in err and "triceps_surae" in err and "monte_carlo" in err
    assert not (tmp_path / "out").exists()


BRACE = """
[study]
name = "b"

[base]
crashes = ["MN", "late"]

[base.custom.late]
activations_from = "braking_optimum"
see_at_slack = false
dynamics = "gait2d"

[base.custom.late.excitation]
shape = "bracing"
latency_s = 0.05
rise_s = 0.01

[base.custom.late.excitation.target]
triceps_surae = 1.0

[factors.latency]
target = "excitation.latency_s"
values = [0.0, 0.1]

[factors.law]
target = "excitation.dynamics"
values = ["gait2d", "thelen2003"]

[factors.level]
target = "excitation.target.soleus"
values = [0.5, 1.0]

[design]
kind = "grid"
"""


RESTRAINT_STUDY = """
[study]
name = "restraints"

[base]
crashes = ["MN"]

[base.restraints]
belt_damping = true

[base.restraints.load_limiter]
shoulder_force_N = 5000.0

[factors.pretensioner]
target = "restraints.pretensioner.enabled"
values = [false, true]

[factors.limit]
target = "restraints.load_limiter.shoulder_force_N"
values = [0.8, 1.2]
mode = "scale"

[design]
kind = "grid"
"""


def test_excitation_keys_and_factors_load(tmp_path, model):
    sf = load_study(write(tmp_path, BRACE), model)
    c = sf.custom["late"]
    assert c.activations_from == "braking_optimum" and c.dynamics == "gait2d"
    assert c.excitation == {"shape": "bracing", "latency_s": 0.05, "rise_s": 0.01}
    assert c.excitation_target == {"gastrocnemius": 1.0, "soleus": 1.0}
    assert sf.n_samples == 8
    assert sf.factors[0].base["excitation.latency_s"] == 0.05 and sf.factors[1].base["excitation.dynamics"] == "gait2d"


@pytest.mark.parametrize("old, new, message", [
    ('latency_s = 0.05\n', '', 'shape = "bracing" needs latency_s'),
    ('dynamics = "gait2d"', 'dynamics = "hill"', "allowed"),
    ('target = "excitation.latency_s"', 'target = "excitation.delay_s"', "unknown excitation target"),
    ('target = "excitation.target.soleus"', 'target = "excitation.target.psoas"', "unknown muscle or group 'psoas'"),
    ('values = ["gait2d", "thelen2003"]', 'values = ["gait2d", "fast"]', "fast"),
    ('values = [0.0, 0.1]', 'values = [0.0, -0.1]', "-0.1"),
    ('activations_from = "braking_optimum"', 'activations_from = "braking_optimum"\nposture = "design"', 'needs posture = "braking_optimum"'),
    ('triceps_surae = 1.0', 'triceps_surae = 1.5', "1.5"),
    ('rise_s = 0.01\n', 'rise_s = 0.01\nstart_s = 0.1\n', 'start_s is not used by shape = "bracing"'),
])
def test_excitation_mistakes_name_the_key(tmp_path, model, old, new, message):
    assert old in BRACE
    probs, text = problems(tmp_path, BRACE.replace(old, new), model)
    assert message in text, text
    assert all(p.line is not None for p in probs), text


def test_excitation_factor_needs_a_custom_excitation(tmp_path, model):
    text = BRACE.replace('[base.custom.late.excitation]\nshape = "bracing"\nlatency_s = 0.05\nrise_s = 0.01\n\n'
                         '[base.custom.late.excitation.target]\ntriceps_surae = 1.0\n', '')
    _, msg = problems(tmp_path, text, model)
    assert "no custom crash of this study has an [excitation] table" in msg, msg


def test_restraint_options_are_base_settings_and_factors(tmp_path, model):
    from footwell.experiments.study import NOT_BRAKING, StudyBase

    sf = load_study(write(tmp_path, RESTRAINT_STUDY), model)
    assert sf.parameters == {"restraints.belt_damping.enabled": True, "restraints.load_limiter.enabled": True,
                             "restraints.load_limiter.shoulder_force_N": 5000.0}
    assert sf.n_samples == 4
    limit = [f for f in sf.factors if f.name == "limit"][0]
    assert limit.base["restraints.load_limiter.shoulder_force_N"] == 5000.0  # scale factors act on the base settings
    base = StudyBase.from_file(sf, model)
    assert base.model.params["restraints"]["belt_damping"]["enabled"]
    # the belt options act in crashes only: the braking optimum is shared across them
    assert all(t.startswith(NOT_BRAKING) for t in ("restraints.pretensioner.enabled", "restraints.load_limiter.shoulder_force_N"))
    assert not "restraints.pelvis_back_contact.enabled".startswith(NOT_BRAKING)


def test_bad_restraint_factors_and_base_settings_are_refused(tmp_path, model):
    text = RESTRAINT_STUDY.replace('values = [false, true]', 'values = [0, 1]').replace("values = [0.8, 1.2]", "values = [0.8, -1.0]")
    text = text.replace("belt_damping = true", "belt_damping = true\npelvis_contact = true")
    probs, msg = problems(tmp_path, text, model)
    assert "restraints.pretensioner.enabled = 0: 0 is not true or false" in msg
    assert "restraints.load_limiter.shoulder_force_N = -" in msg and "out of range" in msg
    assert "base.restraints.pelvis_contact: unknown restraint option. Did you mean 'pelvis_back_contact'?" in msg
    assert all(p.line is not None for p in probs)


INTRUSION_STUDY = """
[study]
name = "intr"

[base]
crashes = ["MN"]

[base.intrusion]
source = "analytic"
floorpan = true
duration_s = 0.05

[factors.magnitude]
target = "intrusion.toepan.rearward_m"
values = [0.0, 0.1]

[design]
kind = "grid"
"""


def test_intrusion_is_a_base_setting_and_factors_vary_it_by_name(tmp_path, model):
    from footwell.experiments.study import NOT_BRAKING, StudyBase, braking_inputs
    from footwell.experiments.design import draw

    sf = load_study(write(tmp_path, INTRUSION_STUDY), model)
    assert sf.parameters == {"intrusion.toepan.enabled": True, "intrusion.floorpan.enabled": True,
                             "intrusion.floorpan.with_toepan": True, "intrusion.toepan.duration_s": 0.05,
                             "contact.corner_contact.enabled": True}
    base = StudyBase.from_file(sf, model)
    assert base.model.params["intrusion"]["toepan"]["enabled"] and base.intrusion is None
    # intrusion acts in crashes only: every sample shares one braking optimum
    assert "intrusion.toepan.rearward_m".startswith(NOT_BRAKING)
    samples = draw(sf.design, sf.factors)
    assert {json_key(braking_inputs(s)) for s in samples} == {json_key(({}, {}))}
    # a file source is read once, for every sample's crashes
    ev5 = Path(__file__).resolve().parents[2] / "examples" / "data" / "v09002.EV5"
    text = INTRUSION_STUDY.replace('source = "analytic"\nfloorpan = true\nduration_s = 0.05',
                                   f'source = "file"\nfile = "{ev5.as_posix()}"\nformat = "ev5"')
    text = text.replace('target = "intrusion.toepan.rearward_m"\nvalues = [0.0, 0.1]', 'target = "braking.heel_gap_m"\nvalues = [0.05]')
    sf2 = load_study(write(tmp_path, text, "f.toml"), model)
    assert sf2.parameters == {"contact.corner_contact.enabled": True} and sf2.intrusion["source"] == "file"
    b2 = StudyBase.from_file(sf2, model)
    assert b2.intrusion is not None and abs(float(b2.intrusion.rearward_m.max()) - 0.13) < 0.01


def json_key(x):
    import json

    return json.dumps(x, sort_keys=True)


def test_bad_intrusion_settings_name_the_study_key_and_line(tmp_path, model):
    text = INTRUSION_STUDY.replace("duration_s = 0.05", "duration_s = 0.05\nrearward_m = 3.0\nunit = \"cm\"\nshape = \"cosine\"")
    probs, msg = problems(tmp_path, text, model)
    assert "base.intrusion.rearward_m: 3.0 is out of range; allowed: a number >= -0.3 and <= 0.6 m" in msg
    assert "base.intrusion.unit: unit is used by source = \"file\" only" in msg
    assert "base.intrusion.shape: 'cosine' is not allowed" in msg
    lines = text.splitlines()
    for p in probs:
        assert p.line is not None and p.key.split(".")[-1] in lines[p.line - 1], (p.key, p.line)
    probs, msg = problems(tmp_path, INTRUSION_STUDY.replace('source = "analytic"', 'source = "file"\nfile = "nowhere.ev5"'), model)
    assert "base.intrusion.file: intrusion file" in msg and "not found" in msg
    assert "base.intrusion.duration_s: duration_s is used by source = \"analytic\" only" in msg
