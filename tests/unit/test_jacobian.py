"""The analytic Jacobian (footwell.numerics.jacobian) against finite differences of the state
derivative, at seeded random states of every kind the simulations meet.

Finite differences: central, steps h_k = 1e-6 max(1, |x_k|) and h_k / 2 per component (m, rad,
m/s, rad/s, L_CEopt are all of order 1), Richardson-extrapolated: J_fd = (4 D(h/2) - D(h)) / 3.
Its error is
  truncation  O(h^4): (h/l)^4 relative, l the shortest length scale of the nonlinearities: the
              friction and damping regularisation velocities (1e-3 m/s; a velocity step moves
              a point by up to 1e-5 m/s in a crash, so (1e-2)^4 = 1e-8) and the foot law's
              p^0.4456 at a shallow penetration p (at p = 0.1 mm, (1e-2)^4); states with a
              loaded point shallower than PEN_MARGIN = 0.1 mm are rejected. (Plain central
              differences at h are off by (h/l)^2, up to 6e-4 measured in crash states, which
              is why the extrapolation is used: the errors fall 4x per halving of h, i.e. they
              are the differences' and not the Jacobian's.)
  rounding    about 6 eps S_i / h, S_i the size of the terms summed in f_i, bounded by the
              row's largest scaled entry (|J_ik| max(1, |x_k|)) times a cancellation factor
              (< 1e2 here): 6 * 1.1e-16 / 1e-6 * 1e2 ~ 1e-7 of the row's largest entry.
Hence, in scaled units (J_ik max(1, |x_k|)), with a factor 10 over both bounds:
  |J - J_fd| <= RTOL |J_fd| + FLOOR max_k |J_fd,ik|,  RTOL = 1e-5, FLOOR = 1e-6.
Measured worst over these tests: 6e-7 relative (entries above 1e-3 of their row's largest)
and 7e-8 of the row's largest entry (docs/performance.md; FOOTWELL_JACOBIAN_REPORT=1 pytest -s
prints them per state). A wrong or missing term is off by O(1) of its own size.
A difference quotient that straddles a switch of the model (a contact point crossing a surface
or its ends, the clamp at F >= 0, a belt going slack, a muscle changing branch) has no meaning:
random states whose branches change within 4 h of them along any coordinate are rejected
(jacobian_helpers.off_switches), as are states with a loaded point shallower than PEN_MARGIN.
"""

from __future__ import annotations

import os
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from corner_helpers import corner_contacts, wedge_points  # noqa: E402
from jacobian_helpers import analytic, central_fd, fd_steps, off_switches, poses, relative_velocity, switch_signature  # noqa: E402

from footwell.model.assembly import LAW_FOOT  # noqa: E402
from footwell.model.schema import MUSCLE_NAMES  # noqa: E402
from footwell.numerics.rhs import derivative  # noqa: E402
from footwell.physics.skeleton_gait2d import frames_cs  # noqa: E402
from footwell.physics.vehicle_pulse import analytic_pulse, vehicle_motion  # noqa: E402
from footwell.simulation import Scenario, design_state, make_inputs, simulate  # noqa: E402

RTOL = 1e-5
FLOOR = 1e-6
PEN_MARGIN = 1e-4  # m


# ----------------------------------------------------------------------------------------------
# helpers


def contact_state(A, inp, t, x):
    """Per loaded (point, surface) and (point, corner): law, penetration, penetration rate and slip
    velocity."""
    _, omega, origin, ovel, cs, sn = frames_cs(x[:9].copy(), x[9:18].copy(), A.joint_offset)
    pose = poses(A, inp, t)
    rows = []
    for i in range(A.cp_seg.size):
        s = A.cp_seg[i]
        lx = cs[s] * A.cp_xy[i, 0] - sn[s] * A.cp_xy[i, 1]
        ly = sn[s] * A.cp_xy[i, 0] + cs[s] * A.cp_xy[i, 1]
        for j in range(A.cp_surf_lo[i], A.cp_surf_hi[i]):
            ux, uy = pose[j, 2:4]
            length = A.surf_frame[j, 2]
            rx = origin[s, 0] + lx - pose[j, 0]
            ry = origin[s, 1] + ly - pose[j, 1]
            rvx, rvy = relative_velocity(pose[j], origin[s, 0] + lx, origin[s, 1] + ly, ovel[s, 0] - omega[s] * ly, ovel[s, 1] + omega[s] * lx)
            along = rx * ux + ry * uy
            dist = -rx * uy + ry * ux
            if 0.0 <= along <= length and dist < 0.0:
                rows.append((A.cp_law[i], -dist, rvx * uy - rvy * ux, rvx * ux + rvy * uy))
    # and per (point, corner) in the corner's wedge (contact.corner_contact on)
    for i, _, d, pdot, vt in corner_contacts(A, pose, x):
        rows.append((A.cp_law[i], d, pdot, vt))
    return np.array(rows).reshape(-1, 4)


def acceptable(A, inp, t, x):
    """Away from every switch (see the module docstring)."""
    c = contact_state(A, inp, t, x)
    if c.size and c[:, 1].min() < PEN_MARGIN:
        return False
    return off_switches(A, inp, t, x, fd_steps(x))


def compare(A, inp, t, x, what):
    """Assert the analytic Jacobian matches central differences; return the worst errors
    (relative to |J_fd|, relative to the row's largest scaled entry)."""
    dx, J = analytic(A, inp, t, x)
    assert np.array_equal(dx, derivative(t, x, A, inp)), what
    h = fd_steps(x)
    D = (4.0 * central_fd(A, inp, t, x, 0.5 * h) - central_fd(A, inp, t, x, h)) / 3.0
    scale = np.maximum(1.0, np.abs(x))
    Js = J * scale
    Ds = D * scale
    row = np.abs(Ds).max(axis=1, keepdims=True)
    err = np.abs(Js - Ds)
    bad = err > RTOL * np.abs(Ds) + FLOOR * row
    if bad.any():
        idx = np.argwhere(bad)[:8]
        lines = [f"J[{i},{k}] = {J[i, k]:.9g}, FD {D[i, k]:.9g}" for i, k in idx]
        raise AssertionError(f"{what}: {bad.sum()} entries off\n" + "\n".join(lines))
    big = np.abs(Ds) > 1e-3 * row
    rel = float((err[big] / np.abs(Ds[big])).max()) if big.any() else 0.0
    worst = (rel, float((err / np.maximum(row, 1e-300)).max()))
    if os.environ.get("FOOTWELL_JACOBIAN_REPORT"):
        print(f"\n{what}: max |J - FD| / |FD| (entries > 1e-3 row max) {worst[0]:.2e}, / row max {worst[1]:.2e}")
    return worst


def random_acceptable(A, inp, t_of, make, rng, n, max_tries=200):
    """n random states (t, x) from make(rng), each acceptable; fails if too few are."""
    out = []
    for _ in range(max_tries):
        t = t_of(rng)
        x = make(rng)
        if acceptable(A, inp, t, x):
            out.append((t, x))
            if len(out) == n:
                return out
    raise AssertionError(f"only {len(out)} of {n} random states away from the switches")


def random_activations(rng):
    return dict(zip(MUSCLE_NAMES, rng.uniform(0.0, 1.0, len(MUSCLE_NAMES))))


# ----------------------------------------------------------------------------------------------
# fixtures


@pytest.fixture(scope="module")
def braking(model):
    from footwell.experiments.run_scenario import braking_optimum

    opt = braking_optimum(model)
    return np.array(opt.evaluation.end_state, float), dict(opt.activations)


@pytest.fixture(scope="module")
def crash(model, braking):
    """MN and NM crash runs from the braking optimum (default pulse, impact at 0.064 s)."""
    from footwell.experiments.crash import crash_scenarios

    x_b, act = braking
    scs = crash_scenarios(model, x_b, act, end_time_s=0.17)
    return {k: (scs[k], simulate(model, scs[k])) for k in ("MN", "NM")}


# ----------------------------------------------------------------------------------------------
# tests


def test_dx_is_evaluates_and_position_rows_are_identity(model, braking, rng):
    A = model.arrays
    x_b, act = braking
    pulse = analytic_pulse("half_sine", 0.1, delta_v_m_per_s=10.0)
    for sc in (Scenario(activations=act), Scenario(activations=None, pulse=pulse), Scenario(activations=random_activations(rng), pulse=pulse)):
        inp = make_inputs(model, sc, x_b)
        for t in (0.0, 0.09, 0.13):
            x = x_b + rng.normal(0.0, 0.01, 24)
            dx, J = analytic(A, inp, t, x)
            assert np.array_equal(dx, derivative(t, x, A, inp))
            assert np.array_equal(J[:9], np.eye(9, 24, 9))


def test_braking_design_posture_pressed_into_the_seat_and_toepan(model, rng):
    """Car at rest, design posture lowered into the seat pan: foot, thigh points loaded."""
    A = model.arrays
    x0 = design_state(model)
    inp = make_inputs(model, Scenario(activations=random_activations(rng)), x0)

    def make(r):
        x = x0.copy()
        x[0] += r.uniform(0.005, 0.02)  # the foot into the toepan
        x[1] -= r.uniform(0.01, 0.03)  # the thighs into the seat pan
        x[2:9] += r.uniform(-0.03, 0.03, 7)
        x[9:18] = r.uniform(-0.3, 0.3, 9)
        x[18:] += r.uniform(-0.05, 0.05, 6)
        return x

    for t, x in random_acceptable(A, inp, lambda r: 0.0, make, rng, 4):
        c = contact_state(A, inp, t, x)
        assert (c[:, 0] == LAW_FOOT).sum() >= 1 and (c[:, 0] != LAW_FOOT).sum() >= 10
        compare(A, inp, t, x, "braking, design posture")


def test_braking_optimum_end_state(model, braking, rng):
    """The static-braking optimum (foot on the toepan, seat and back loaded) and perturbations."""
    A = model.arrays
    x_b, act = braking
    inp = make_inputs(model, Scenario(activations=act), x_b)

    def make(r):
        x = x_b.copy()
        x[:9] += r.normal(0.0, 2e-3, 9)
        x[9:18] += r.normal(0.0, 0.05, 9)
        x[18:] += r.normal(0.0, 0.01, 6)
        return x

    states = random_acceptable(A, inp, lambda r: 0.0, make, rng, 4)
    for t, x in states:
        compare(A, inp, t, x, "braking optimum")


def perturbed_samples(res, during):
    """(t_of, make) for random_acceptable: a random sample of ``res`` among the indices ``during``,
    and its state perturbed (angles 1e-3 rad or m, velocities 0.05, CE lengths 0.005)."""
    picked = {}

    def t_of(r):
        picked["k"] = int(r.choice(during))
        return float(res.t[picked["k"]])

    def make(r):
        x = res.x[picked["k"]].copy()
        x[:9] += r.normal(0.0, 1e-3, 9)
        x[9:18] += r.normal(0.0, 0.05, 9)
        x[18:] += r.normal(0.0, 0.005, 6)
        return x

    return t_of, make


@pytest.mark.parametrize("muscles", ["MN", "NM", "random"])
def test_crash_states(model, crash, rng, muscles):
    """States of the MN crash (or NM: muscles off) during the pulse, perturbed; belts on."""
    A = model.arrays
    sc, res = crash["MN" if muscles == "random" else muscles]
    if muscles == "random":
        sc = replace(sc, activations=random_activations(rng))
    inp = make_inputs(model, sc, sc.initial_state)
    during = np.flatnonzero((res.t > 0.07) & (res.t < 0.16))
    t_of, make = perturbed_samples(res, during)

    loaded_foot = False
    belt = False
    for t, x in random_acceptable(A, inp, t_of, make, rng, 5):
        c = contact_state(A, inp, t, x)
        loaded_foot |= bool((c[:, 0] == LAW_FOOT).any())
        # the signature ends with the two belts' "stretched" and, muscles on, 6 x 6 muscle switches
        sig = switch_signature(A, inp, t, x)
        n_mus = 36 if inp.muscles_on else 0
        belt |= bool(sig[sig.size - n_mus - 2 : sig.size - n_mus].any())
        compare(A, inp, t, x, f"crash {muscles}, t = {t:.4f}")
    assert loaded_foot and belt


@pytest.mark.parametrize("belts", [True, False])
def test_free_flight(model, rng, belts):
    """The body lifted clear of every surface (no contact loaded), crash pulse active."""
    A = model.arrays
    x0 = design_state(model)
    sc = Scenario(activations=random_activations(rng), pulse=analytic_pulse("half_sine", 0.1, delta_v_m_per_s=15.0), belts=belts)
    inp = make_inputs(model, sc, x0)

    def make(r):
        x = x0.copy()
        x[0] += r.uniform(-0.05, 0.05)
        x[1] += r.uniform(0.25, 0.35)
        x[2:9] += r.uniform(-0.2, 0.2, 7)
        x[9:18] = r.uniform(-2.0, 2.0, 9)
        x[18:] += r.uniform(-0.1, 0.1, 6)
        return x

    for t, x in random_acceptable(A, inp, lambda r: r.uniform(0.07, 0.16), make, rng, 4):
        assert contact_state(A, inp, t, x).size == 0
        compare(A, inp, t, x, "free flight")


def test_contacts_in_the_regularised_damping_and_friction_region(model, braking, rng):
    """Loaded points moving slower than the damping regularisation velocity (and the friction
    smoothing velocity): the foot law's continued damping term and linear friction."""
    A = model.arrays
    x_b, act = braking
    inp = make_inputs(model, Scenario(activations=act), x_b)
    v_reg = A.foot_law[5]

    def make(r):
        x = x_b.copy()
        x[1] -= r.uniform(0.0, 0.01)
        x[2:9] += r.normal(0.0, 0.01, 7)
        x[9:18] = r.normal(0.0, 1e-4, 9)
        return x

    n_reg = 0
    for t, x in random_acceptable(A, inp, lambda r: 0.0, make, rng, 4):
        c = contact_state(A, inp, t, x)
        foot = c[c[:, 0] == LAW_FOOT]
        assert foot.size and np.all(np.abs(foot[:, 2]) < v_reg) and np.all(np.abs(c[:, 3]) < A.v_friction)
        n_reg += foot.shape[0]
        compare(A, inp, t, x, "regularised damping")
    assert n_reg >= 4


def test_muscle_branches_and_zero_length_taper(model, rng):
    """Muscles shortening and lengthening (both branches of the force balance), in and out of
    the zero-length taper: CE lengths set from random SEE elongations, ankle plantarflexed so
    that the triceps surae run short."""
    A = model.arrays
    x0 = design_state(model)
    inp0 = make_inputs(model, Scenario(activations=random_activations(rng)), x0)
    seen = set()
    n = 0
    for _ in range(200):
        act = random_activations(rng)
        inp = inp0._replace(act=np.array([act[m] for m in MUSCLE_NAMES]))
        x = x0.copy()
        x[1] += 0.3  # clear of the surfaces: the muscles alone
        x[3:6] += rng.uniform(-0.2, 0.2, 3)
        x[5] -= rng.uniform(0.2, 0.45)
        x[9:18] = rng.uniform(-1.0, 1.0, 9)
        lm = A.mus_lmuscle - (A.mus_ma * (x[3:6] - A.mus_qref)).sum(axis=1)
        u = A.mus_lslack * A.mus_umax * rng.uniform(-0.3, 1.2, 6)
        x[18:] = np.maximum((lm - A.mus_lslack - u) / A.mus_lceopt, rng.uniform(0.03, 0.15, 6))
        t = 0.0
        if not acceptable(A, inp, t, x):
            continue
        sig = switch_signature(A, inp, t, x)[-36:].reshape(6, 6)
        for k in range(6):
            seen.add((bool(sig[k, 1]), bool(sig[k, 2])))  # (shortening branch, above the taper)
        compare(A, inp, t, x, "muscles")
        n += 1
        if n >= 6 and len(seen) == 4:
            break
    assert seen == {(True, True), (True, False), (False, True), (False, False)}


def test_jacobian_vector_products_match_directional_differences(model, crash, rng):
    """J v against (f(x + e v) - f(x - e v)) / 2e for random directions v (scaled by the
    state's natural size), at perturbed MN crash states."""
    A = model.arrays
    sc, res = crash["MN"]
    inp = make_inputs(model, sc, sc.initial_state)
    k = int(np.argmin(np.abs(res.t - 0.11)))
    t = float(res.t[k])

    def make(r):
        return res.x[k] + r.normal(0.0, 1e-3, 24)

    scale = np.maximum(1.0, np.abs(res.x[k]))
    e = 1e-6
    for t, x in random_acceptable(A, inp, lambda r: t, make, rng, 2):
        _, J = analytic(A, inp, t, x)
        for _ in range(3):
            v = rng.normal(size=24) * scale
            v /= np.linalg.norm(v / scale)
            d1 = (derivative(t, x + e * v, A, inp) - derivative(t, x - e * v, A, inp)) / (2 * e)
            d2 = (derivative(t, x + 0.5 * e * v, A, inp) - derivative(t, x - 0.5 * e * v, A, inp)) / e
            d = (4.0 * d2 - d1) / 3.0  # Richardson, as in compare()
            jv = J @ v
            # the error model of compare(): relative RTOL plus the rounding floor of the largest term
            bound = RTOL * np.abs(d) + FLOOR * (np.abs(J) * np.abs(v)).max(axis=1)
            assert np.all(np.abs(jv - d) <= bound), np.max(np.abs(jv - d) / bound)


def test_failed_evaluation_status_is_returned(model):
    """A state the state derivative cannot evaluate gives its status, not a Jacobian."""
    from footwell.numerics.jacobian import jacobian, new_jacobian_workspace
    from footwell.numerics.rhs import STATUS_OK, evaluate, new_workspace

    A = model.arrays
    x = design_state(model)
    x[4] = np.nan
    inp = make_inputs(model, Scenario(activations={}), design_state(model))
    dx, J = np.empty(24), np.full((24, 24), 7.0)
    expected = evaluate(0.0, x, A, inp, new_workspace(), np.empty(24), np.empty(1))
    assert expected != STATUS_OK
    assert jacobian(0.0, x, A, inp, new_workspace(), new_jacobian_workspace(), dx, J) == expected
    assert np.all(J == 7.0)


def test_time_varying_activation_from_the_table(model, rng):
    """With activation dynamics and a bracing excitation, the activation is a function of t
    only: the Jacobian is the constant-activation one evaluated with a(t), and matches finite
    differences while the activation is rising."""
    from footwell.physics.activation_dynamics import ActivationDynamics, activation_interval, activation_now, excitation_history

    A = model.arrays
    x0 = design_state(model)
    mn = np.array([0.0, 0.0, 0.0, 0.29, 0.0, 0.18])
    sc = Scenario(activations=dict(zip(MUSCLE_NAMES, mn)), excitation=excitation_history("bracing", mn, np.ones(6), impact_time_s=0.064,
                                                                                           latency_s=0.03, rise_s=0.02),
                  activation_dynamics=ActivationDynamics.from_params(model.params, "thelen2003"))
    inp = make_inputs(model, sc, x0)
    assert inp.act_t.size > 100
    n = 0
    for t in rng.uniform(0.095, 0.13, 40):
        i = activation_interval(t, inp.act_t)
        a = np.array([activation_now(t, k, i, inp.act_t, inp.act_a, inp.act_da, inp.act_a_before, inp.act_da_before) for k in range(6)])
        assert np.all(a > mn) and np.all(a < 1.0)
        x = x0.copy()
        x[1] += 0.3  # clear of the surfaces
        x[9:18] = rng.uniform(-0.5, 0.5, 9)
        lm = A.mus_lmuscle - (A.mus_ma * (x[3:6] - A.mus_qref)).sum(axis=1)
        x[18:] = (lm - A.mus_lslack - A.mus_lslack * A.mus_umax * rng.uniform(0.2, 1.0, 6)) / A.mus_lceopt  # SEEs taut
        if not acceptable(A, inp, t, x):
            continue
        compare(A, inp, t, x, "activation table")
        # the same Jacobian as with that activation held constant
        const = inp._replace(act=a, act_t=np.zeros(0), act_a=np.zeros((0, 6)), act_da=np.zeros((0, 6)),
                             act_a_before=np.zeros((0, 6)), act_da_before=np.zeros((0, 6)))
        dx1, J1 = analytic(A, inp, t, x)
        dx2, J2 = analytic(A, const, t, x)
        assert np.allclose(J1, J2, rtol=1e-12, atol=1e-9) and np.allclose(dx1, dx2, rtol=1e-12, atol=1e-9)
        n += 1
        if n >= 5:
            break
    assert n >= 3
@pytest.mark.parametrize("pulse_on", [False, True])
def test_knee_bolster_in_contact(model, rng, pulse_on):
    """The knee bolster option on (issue 13): both knees pressed into the bolster, feet on the
    toepan, thighs on the seat; car at rest, or during a crash pulse with the belts on."""
    from footwell.model.assembly import REGIONS, SURFACES

    mk = model.with_overrides({"knee.bolster.enabled": True, "knee.bolster.gap_m": 0.0})
    A = mk.arrays
    x0 = design_state(mk)
    pulse = analytic_pulse("half_sine", 0.1, delta_v_m_per_s=10.0) if pulse_on else None
    inp = make_inputs(mk, Scenario(activations=random_activations(rng), pulse=pulse, impact_time_s=0.0), x0)
    knee = [REGIONS.index("knee_r"), REGIONS.index("knee_l")]

    def make(r):
        x = x0.copy()
        x[0] += r.uniform(0.01, 0.03)  # forward: knees into the bolster, feet into the toepan
        x[1] -= r.uniform(0.0, 0.01)
        x[2:9] += r.uniform(-0.02, 0.02, 7)
        x[9:18] = r.uniform(-0.5, 0.5, 9)
        x[18:] += r.uniform(-0.05, 0.05, 6)
        return x

    t_of = (lambda r: r.uniform(0.02, 0.08)) if pulse_on else (lambda r: 0.0)
    for t, x in random_acceptable(A, inp, t_of, make, rng, 3):
        # both knee points loaded (the knee centre behind the bolster's knee-centre line)
        on = np.flatnonzero(np.isin(A.cp_region, knee))
        _, omega, origin, ovel, cs, sn = frames_cs(x[:9].copy(), x[9:18].copy(), A.joint_offset)
        vd = vehicle_motion(t, inp.pulse_t0, inp.pulse_dt, inp.pulse_a, inp.pulse_v, inp.pulse_d)[0]
        s = A.surfaces[SURFACES.index("knee_bolster")]
        u = (s[2:4] - s[:2]) / np.hypot(*(s[2:4] - s[:2]))
        for i in on:
            k = origin[A.cp_seg[i] + 1]  # the knee centre (shank origin)
            assert -((k[0] - s[0] - vd) * -u[1] + (k[1] - s[1]) * u[0]) > PEN_MARGIN
        compare(A, inp, t, x, f"knee bolster, pulse {pulse_on}, t = {t:.4f}")


# ----------------------------------------------------------------------------------------------
# the restraint options (issue 13), each on: belt damping, pretensioner, load limiter, pelvis
# contact. Each case's crash is simulated with the option and states are drawn where it acts.

RESTRAINT_CASES = {
    # (parameter overrides, window of crash times to draw states from, what must be seen)
    "belt_damping": ({"restraints.belt_damping.enabled": True}, (0.07, 0.2), "damped"),
    "pretensioner": ({"restraints.pretensioner.enabled": True, "restraints.pretensioner.lap_pull_in_m": 0.005,
                      "restraints.pretensioner.duration_s": 0.03}, (0.077, 0.105), "stroke"),
    "pretensioner_damped": ({"restraints.pretensioner.enabled": True, "restraints.belt_damping.enabled": True,
                             "restraints.pretensioner.duration_s": 0.03}, (0.077, 0.105), "stroke"),
    "load_limiter": ({"restraints.load_limiter.enabled": True, "restraints.load_limiter.lap_limited": True,
                      "restraints.load_limiter.lap_force_N": 4000.0}, (0.12, 0.2), "capped"),
    "pelvis_back_contact": ({"restraints.pelvis_back_contact.enabled": True}, (0.23, 0.3), "pelvis"),
    "all": ({"restraints.belt_damping.enabled": True, "restraints.pretensioner.enabled": True, "restraints.load_limiter.enabled": True,
             "restraints.pelvis_back_contact.enabled": True}, (0.07, 0.3), "capped"),
}


@pytest.mark.parametrize("case", list(RESTRAINT_CASES))
def test_crash_states_with_restraint_options(model, braking, rng, case):
    """Perturbed states of an MN crash run with the option on, drawn where it acts: belts
    stretching and unloading (damping), the pretensioner's stroke, a belt on the load
    limiter's plateau, the pelvis point in the seat back. The option must be seen acting in
    at least one accepted state, so the test cannot pass on states where it does nothing."""
    from footwell.experiments.crash import crash_scenarios
    from footwell.numerics.rhs import OUT, outputs_along

    overrides, (t0, t1), must = RESTRAINT_CASES[case]
    m = model.with_overrides(overrides)
    A = m.arrays
    x_b, act = braking
    sc = crash_scenarios(m, x_b, act, end_time_s=t1 + 0.005)["MN"]
    res = simulate(m, sc)
    assert res.success, res.message
    inp = make_inputs(m, sc, sc.initial_state)
    during = np.flatnonzero((res.t > t0) & (res.t < t1))
    t_of, make = perturbed_samples(res, during)

    seen = False
    for t, x in random_acceptable(A, inp, t_of, make, rng, 6, max_tries=400):
        out = outputs_along(np.array([t]), x[None, :], A, inp)[0]
        for b, name in enumerate(("lap", "shoulder")):
            f = out[OUT[f"F_{name}_belt_N"]]
            rest = out[OUT[f"belt_rest_length_{name}_m"]]
            if must == "damped":
                # the tension differs from the undamped spring's by more than 10 N
                spring = outputs_along(np.array([t]), x[None, :], A, inp._replace(belt_damping_on=False))[0][OUT[f"F_{name}_belt_N"]]
                seen |= bool(f > 0.0 and abs(f - spring) > 10.0)
            elif must == "stroke":
                u = (t - inp.pretension_t_fire) / inp.pretension_duration
                seen |= bool(0.0 < u < 1.0 and f > 0.0 and rest < inp.belt_rest[b] - 1e-6)
            elif must == "capped":
                seen |= bool(f == inp.belt_force_limit[b])
        if must == "pelvis":
            seen |= bool(out[OUT["seat_back_pelvis_Fn_N"]] > 0.0)
        compare(A, inp, t, x, f"crash with {case}, t = {t:.4f}")
    assert seen, f"{case}: no accepted state had the option acting ({must})"


def test_belt_damping_changes_the_jacobian_through_the_velocities(model, braking, rng):
    """With damping the belt force depends on the HAT's velocities: the qdd columns of the qd
    states differ from the undamped model's by the damping term alone (and are compared with
    finite differences above); without it they do not depend on the belt at all."""
    from footwell.experiments.crash import crash_scenarios

    x_b, act = braking
    m_d = model.with_overrides({"restraints.belt_damping.enabled": True})
    sc = crash_scenarios(m_d, x_b, act, end_time_s=0.13)["MN"]
    res = simulate(m_d, sc)
    x = res.x[-1]
    t = float(res.t[-1])
    _, J_d = analytic(m_d.arrays, make_inputs(m_d, sc, sc.initial_state), t, x)
    _, J_0 = analytic(model.arrays, make_inputs(model, sc, sc.initial_state), t, x)
    d = np.abs(J_d[9:18, 9:18] - J_0[9:18, 9:18]).max()
    assert d > 1.0  # 1/s: the damping's contribution to dqdd/dqd, per unit velocity
    assert np.array_equal(J_d[9:18, 18:], J_0[9:18, 18:])  # the CE lengths do not see the belts


#: the intrusion option with every coordinate moving: the toepan translates rearward and up and
#: turns toe-up about its lower end, the floorpan follows its own profile and turns the other way
INTRUSION_ON = {"intrusion.toepan.enabled": True, "intrusion.toepan.rearward_m": 0.15, "intrusion.toepan.upward_m": 0.04,
                "intrusion.toepan.rotation_deg": 12.0, "intrusion.toepan.onset_after_impact_s": 0.0, "intrusion.toepan.duration_s": 0.08,
                "intrusion.floorpan.enabled": True, "intrusion.floorpan.with_toepan": False, "intrusion.floorpan.rearward_m": 0.08,
                "intrusion.floorpan.upward_m": 0.02, "intrusion.floorpan.rotation_deg": -6.0, "intrusion.floorpan.pivot_along_m": 0.5,
                "intrusion.floorpan.onset_after_impact_s": 0.0, "intrusion.floorpan.duration_s": 0.08,
                "intrusion.floorpan.shape": "smoothstep_c1"}


@pytest.mark.parametrize("muscles", ["MN", "NM"])
def test_crash_states_with_a_moving_rotating_toepan_and_floorpan(model, braking, rng, muscles):
    """Intrusion on (issue 13): states of a crash while the toepan and floorpan translate and
    rotate relative to the car (their angular velocity nonzero), feet loaded on the moving
    surfaces: the rotating surface's velocity field adds -W D Z to dF/dP."""
    from footwell.experiments.crash import crash_scenarios

    mi = model.with_overrides(INTRUSION_ON)
    A = mi.arrays
    x_b, act = braking
    sc = crash_scenarios(mi, x_b, act, end_time_s=0.15)[muscles]
    res = simulate(mi, sc)
    assert res.success
    inp = make_inputs(mi, sc, sc.initial_state)
    during = np.flatnonzero((res.t > 0.08) & (res.t < 0.135))
    t_of, make = perturbed_samples(res, during)

    on_moving = 0
    for t, x in random_acceptable(A, inp, t_of, make, rng, 5):
        pose = poses(A, inp, t)
        assert abs(pose[0, 8]) > 0.1 and abs(pose[1, 8]) > 0.05  # both surfaces turning (rad/s)
        c = contact_state(A, inp, t, x)
        on_moving += int((c[:, 0] == LAW_FOOT).sum())
        compare(A, inp, t, x, f"intrusion, crash {muscles}, t = {t:.4f}")
    assert on_moving >= 5


@pytest.mark.parametrize("muscles", ["MN", "NM"])
def test_crash_states_with_points_in_the_corner(model, braking, rng, muscles):
    """Corner contact on (contact.corner_contact) and 17 cm of toepan intrusion with the floorpan
    following: the heels are driven into the wedge under the toepan-floorpan junction and load
    its corner point (radial normal: dn/dP = -(I - n n^T)/d and the rest of the corner's K, D)."""
    from footwell.experiments.crash import crash_scenarios

    mi = model.with_overrides({"contact.corner_contact.enabled": True, "intrusion.toepan.enabled": True,
                               "intrusion.toepan.rearward_m": 0.17, "intrusion.floorpan.enabled": True,
                               "intrusion.floorpan.with_toepan": True})
    A = mi.arrays
    x_b, act = braking
    sc = crash_scenarios(mi, x_b, act, end_time_s=0.16)[muscles]
    res = simulate(mi, sc)
    assert res.success
    inp = make_inputs(mi, sc, sc.initial_state)
    during = np.array([k for k in range(res.t.size) if wedge_points(A, poses(A, inp, float(res.t[k])), res.x[k])])
    assert during.size > 50
    t_of, make = perturbed_samples(res, during)
    in_corner = 0
    for t, x in random_acceptable(A, inp, t_of, make, rng, 5):
        in_corner += len(corner_contacts(A, poses(A, inp, t), x))
        compare(A, inp, t, x, f"corner, intrusion 17 cm, crash {muscles}, t = {t:.4f}")
    assert in_corner >= 5
