"""The simulation function: result objects, pickling, forces relative to the moving interior,
the ankle joint force, and agreement of the compiled integrators with scipy."""

import pickle

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from footwell.numerics.rhs import NOUT, OUT, OUTPUT_NAMES, derivative, evaluate, new_workspace
from footwell.physics.vehicle_pulse import analytic_pulse
from footwell.simulation import Scenario, SolverOptions, design_state, make_inputs, simulate

PULSE = analytic_pulse("half_sine", 0.1, delta_v_m_per_s=35 / 3.6)


def test_result_object_and_pickling(model):
    sc = Scenario(name="short", activations={"vasti": 0.2}, pulse=PULSE, impact_time_s=0.01, end_time_s=0.05)
    r = simulate(model, sc)
    assert r.status == "success" and r.success and r.message == "success"
    assert r.t[0] == 0.0 and r.t[-1] == pytest.approx(0.05) and r.x.shape == (r.t.size, 24)
    for name in ("F_RF_N", "F_AT_N", "F_AJ_N", "F_lap_belt_N", "F_vasti_N", "trunk_forward_m", "angle_knee_r_deg"):
        assert r.series(name).shape == r.t.shape
    with pytest.raises(KeyError, match="Did you mean"):
        r.series("F_RF")
    r2 = pickle.loads(pickle.dumps(r))
    assert np.array_equal(r2.x, r.x) and r2.outputs.keys() == r.outputs.keys()
    sc2 = pickle.loads(pickle.dumps(sc))
    assert sc2.pulse.delta_v_m_per_s == pytest.approx(PULSE.delta_v_m_per_s)


def test_contact_forces_follow_the_moving_interior(model):
    """Moving body and interior together by the same displacement and velocity changes nothing."""
    A = model.arrays
    x = design_state(model)
    x[9:18] = 0.0
    sc = Scenario(activations={"vasti": 0.2, "gastrocnemius": 0.2}, initial_state=x, pulse=PULSE, impact_time_s=0.0)
    inp = make_inputs(model, sc, x)
    dx0, out0 = np.zeros(24), np.zeros(NOUT)
    evaluate(-1.0, x, A, inp, new_workspace(), dx0, out0)  # before the impact: interior at rest
    t = 0.05
    out1, dx1 = np.zeros(NOUT), np.zeros(24)
    evaluate(t, x, A, inp, new_workspace(), dx1, out1)
    d, v = out1[OUT["vehicle_x_m"]], out1[OUT["vehicle_vx_m_per_s"]]
    assert d < -0.05 and v < -3.0
    y = x.copy()
    y[0] += d
    y[9] += v
    dx2, out2 = np.zeros(24), np.zeros(NOUT)
    evaluate(t, y, A, inp, new_workspace(), dx2, out2)
    for name in ("rearfoot_l_Fx_N", "forefoot_r_Fn_N", "seat_pan_r_Fy_N", "seat_back_Fn_N", "F_AJ_N"):
        assert out2[OUT[name]] == pytest.approx(out0[OUT[name]], rel=1e-9, abs=1e-9)
    # the accelerations are the same too (Galilean invariance of the contacts)
    np.testing.assert_allclose(dx2[9:18], dx0[9:18], rtol=1e-8, atol=1e-8)


def test_ankle_joint_force_in_static_equilibrium(model):
    """After settling into static braking, F_AJ equals |external load on the foot + foot weight|."""
    act = {"glutei": 0.21, "vasti": 0.08, "gastrocnemius": 0.34, "soleus": 0.1}
    sc = Scenario(activations=act, end_time_s=3.0, solver=SolverOptions(output_interval_s=0.01))
    r = simulate(model, sc)
    assert r.success
    qdd = derivative(3.0, r.x[-1], model.arrays, make_inputs(model, sc, r.x[0]))[9:18]
    assert np.abs(qdd).max() < 0.05  # static: accelerations negligible against g
    o = {k: r.outputs[k][-1] for k in r.outputs}
    m_foot = model.arrays.seg_mass[3]
    fx = o["rearfoot_r_Fx_N"] + o["forefoot_r_Fx_N"]
    fy = o["rearfoot_r_Fy_N"] + o["forefoot_r_Fy_N"] - m_foot * 9.81
    assert np.hypot(fx, fy) > 100.0  # the braking right foot carries load
    assert o["F_AJ_N"] == pytest.approx(np.hypot(fx, fy), rel=0.01)
    # the hinge force is what the shank applies: it balances external load and weight
    assert o["F_ankle_hinge_r_x_N"] == pytest.approx(-fx, abs=0.01 * np.hypot(fx, fy))
    assert o["F_ankle_hinge_r_y_N"] == pytest.approx(-fy, abs=0.01 * np.hypot(fx, fy))
    # the bone-on-bone force adds the Achilles tendon pull to the hinge force
    assert o["F_AJC_N"] > o["F_AJ_N"] and o["F_AJC_N"] <= o["F_AJ_N"] + o["F_AT_N"] + 1e-9


@pytest.mark.parametrize("method", ["bdf", "auto", "bs32", "dopri5", "ros34pw2"])
def test_compiled_integrators_agree_with_scipy(model, method):
    x0 = design_state(model)
    sc = Scenario(activations={"vasti": 0.2, "gastrocnemius": 0.25}, initial_state=x0, pulse=PULSE, impact_time_s=0.02, end_time_s=0.12,
                  solver=SolverOptions(method=method, rtol=1e-10, atol=1e-12, output_interval_s=1e-3))
    r = simulate(model, sc)
    assert r.success
    inp = make_inputs(model, sc, x0)
    A = model.arrays
    ref = solve_ivp(lambda t, y: derivative(t, y, A, inp), (0.0, 0.12), x0, method="Radau", t_eval=r.t, rtol=1e-10, atol=1e-12)
    assert ref.success
    np.testing.assert_allclose(r.x[:, :9], ref.y.T[:, :9], atol=2e-6)
    np.testing.assert_allclose(r.x[:, 9:18], ref.y.T[:, 9:18], atol=2e-4)


def test_bdf_dense_output_is_accurate_in_the_stiff_crash(model):
    """BDF's outputs come from its interpolating polynomial between steps (up to 1 ms apart).
    In the MN crash, with the sticky friction's stiff mode, the sampled hinge force F_AJ at the
    default tolerances follows a run 1000x tighter to within 1 % of its peak at every sample
    (no chatter, no overshoot between steps), and the peaks to 1e-3."""
    from footwell.experiments.crash import CRASH_SOLVER, crash_scenarios
    from footwell.experiments.run_scenario import braking_optimum

    opt = braking_optimum(model)
    sc = crash_scenarios(model, opt.evaluation.end_state, opt.activations)["MN"]
    r = simulate(model, sc)
    ref = simulate(model, replace(sc, solver=CRASH_SOLVER.tightened(1000)))
    assert r.solver["method"] == "bdf" and r.stats["n_accepted"] < 0.5 * r.t.size  # outputs between steps
    win = (r.t >= 0.064) & (r.t <= 0.164)
    for k in ("F_AJ_N", "F_RF_N", "F_AT_N"):
        a, b = r.outputs[k][win], ref.outputs[k][win]
        assert np.max(np.abs(a - b)) < 0.01 * np.max(np.abs(b)), k
        assert abs(a.max() - b.max()) < 1e-3 * b.max(), k


def test_bad_solver_method(model):
    with pytest.raises(ValueError, match="unknown solver method"):
        simulate(model, Scenario(solver=SolverOptions(method="euler")))


def test_interior_follows_the_double_integral_of_the_pulse(model):
    sc = Scenario(activations=None, pulse=PULSE, impact_time_s=0.02, end_time_s=0.2, solver=SolverOptions(output_interval_s=1e-3))
    r = simulate(model, sc)
    tau = np.clip(r.t - 0.02, 0.0, None)
    d_ref = np.interp(tau, PULSE.time_s, PULSE.displacement_m())
    after = tau > PULSE.duration_s
    d_ref[after] = PULSE.displacement_m()[-1] + PULSE.velocity_m_per_s()[-1] * (tau[after] - PULSE.duration_s)
    np.testing.assert_allclose(r.outputs["vehicle_x_m"], d_ref, atol=1e-6)
    np.testing.assert_allclose(r.outputs["vehicle_vx_m_per_s"][-1], -PULSE.delta_v_m_per_s, rtol=1e-12)


def test_auto_switching_goes_implicit_when_stiff_and_agrees_with_each_method(model):
    """Settling into the seat: first a transient (explicit is cheaper), then sticky friction
    (stiff). 'auto' must take far fewer steps than the explicit method alone, end where both
    single methods end, and start explicitly (its first steps equal BS3's)."""
    x0 = design_state(model)
    runs = {}
    for method in ("auto", "bs32", "ros34pw2"):
        sc = Scenario(activations={"vasti": 0.3, "soleus": 0.2}, initial_state=x0, pulse=None, end_time_s=0.6,
                      solver=SolverOptions(method=method, output_interval_s=1e-3, max_step_s=0.05))
        runs[method] = simulate(model, sc)
        assert runs[method].success
    auto, bs3, ros = runs["auto"], runs["bs32"], runs["ros34pw2"]
    assert auto.stats["n_accepted"] + auto.stats["n_rejected"] < 0.5 * (bs3.stats["n_accepted"] + bs3.stats["n_rejected"])
    np.testing.assert_allclose(auto.x[-1, :9], bs3.x[-1, :9], atol=1e-5)
    np.testing.assert_allclose(auto.x[-1, :9], ros.x[-1, :9], atol=1e-5)
    np.testing.assert_array_equal(auto.x[:10], bs3.x[:10])


def test_outputs_in_two_threads_equal_one_pass(model):
    from footwell.numerics.rhs import outputs_along
    from footwell.simulation import outputs_in_two_threads

    sc = Scenario(activations={"vasti": 0.3}, pulse=PULSE, impact_time_s=0.02, end_time_s=0.15, solver=SolverOptions(output_interval_s=1e-4))
    r = simulate(model, sc)
    inp = make_inputs(model, sc, design_state(model))
    one = outputs_along(r.t, r.x, model.arrays, inp)
    two = outputs_in_two_threads(r.t, r.x, model.arrays, inp, min_samples=10)
    np.testing.assert_array_equal(one, two)


def test_bdf_in_pieces_is_bit_identical_to_one_run(model):
    """bdf_resume paused every few output rows and called again goes on exactly where it stopped:
    the same states, evaluations, steps and counters as one uninterrupted run."""
    from footwell.numerics import integrators as integ
    from footwell.simulation import STATE_BOUNDS

    x0 = design_state(model)
    sc = Scenario(activations={"vasti": 0.3, "soleus": 0.2}, initial_state=x0, pulse=None, end_time_s=0.4)
    inp = make_inputs(model, sc, x0)
    opts = SolverOptions(rtol=1e-5)
    t_out = np.linspace(0.0, 0.4, 401)
    args = (0.0, x0, 0.4, t_out, model.arrays, inp, opts.rtol, opts.atol_vector(), 0.0, opts.max_step_s, opts.max_steps, STATE_BOUNDS)
    x_one, c_one = np.zeros((401, 24)), np.zeros(4)
    one = integ.bdf(*args, x_one, c_one, np.zeros((0, 3)))
    x_pcs, c_pcs = np.zeros((401, 24)), np.zeros(4)
    state = integ.new_bdf_state(24, opts.rtol)
    pauses, stop = 0, 0
    while True:
        stop += 37
        r = integ.bdf_resume(*args, x_pcs, c_pcs, np.zeros((0, 3)), state, stop)
        if r[0] != integ.PAUSED:
            break
        pauses += 1
        assert r[1] >= stop  # paused only once the rows up to stop are written
    assert one[0] == integ.SUCCESS and pauses >= 9
    assert r == one
    np.testing.assert_array_equal(x_pcs, x_one)
    np.testing.assert_array_equal(c_pcs, c_one)


def test_outputs_while_integrating_equal_one_pass_after(model):
    """The crash's outputs, computed in a second thread from the rows already written while the
    integration goes on (OutputPipeline), equal one pass over the finished run, across the impact."""
    from footwell.numerics.rhs import outputs_along
    from footwell.simulation import OutputPipeline

    sc = Scenario(activations={"vasti": 0.3}, pulse=PULSE, impact_time_s=0.02, end_time_s=0.15, solver=SolverOptions(output_interval_s=1e-4))
    assert sc.solver.method == "bdf" and 1501 >= OutputPipeline.MIN_ROWS
    r = simulate(model, sc)
    assert r.success and r.t.size == 1501
    inp = make_inputs(model, sc, design_state(model))
    one = outputs_along(r.t, r.x, model.arrays, inp)
    for k, name in enumerate(OUTPUT_NAMES):
        np.testing.assert_array_equal(r.outputs[name], one[:, k], err_msg=name)
    # and the same states as the integration without the pipeline
    from footwell.simulation import _integrate_phases

    x_out = np.zeros((r.t.size, 24))
    res = _integrate_phases(model.arrays, inp, sc.solver, sc.solver.atol_vector(), design_state(model), r.t.copy(), x_out, 0.0, 0.15, 0.02)
    assert res[1] == r.t.size
    np.testing.assert_array_equal(x_out, r.x)


def test_bdf_newton_tolerance(model):
    """The BDF's Newton tolerance: scipy's rule by default, a given value otherwise (stored in the
    state the kernel reads), refused when not positive; a looser one saves Newton iterations on
    the braking transient and ends within the error tolerance of the default's end state."""
    import math

    from footwell.experiments.braking import BRAKING_SOLVER
    from footwell.numerics import integrators as integ
    from footwell.simulation import STATE_BOUNDS

    assert integ.bdf_newton_tol(3e-6) == pytest.approx(math.sqrt(3e-6))
    assert integ.bdf_newton_tol(1e-2) == 0.03 and integ.bdf_newton_tol(1e-13) == pytest.approx(2.2e-2)
    assert integ.bdf_newton_tol(3e-6, 0.3) == 0.3
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="newton_tol must be a positive number"):
            integ.bdf_newton_tol(1e-6, bad)
    assert integ.new_bdf_state(24, 3e-6).scal[integ._BS_NEWTON_TOL] == integ.bdf_newton_tol(3e-6)  # scipy's rule
    assert integ.new_bdf_state(24, 3e-6, 0.3).scal[integ._BS_NEWTON_TOL] == 0.3
    assert BRAKING_SOLVER.newton_tol == 0.3 and SolverOptions().newton_tol is None

    x0 = design_state(model)
    sc = Scenario(activations={"vasti": 0.29, "soleus": 0.18}, initial_state=x0, pulse=None, end_time_s=0.3)
    inp = make_inputs(model, sc, x0)
    s = BRAKING_SOLVER
    args = (0.0, x0, 0.3, np.array([0.3]), model.arrays, inp, s.rtol, s.atol_vector(), 0.0, s.max_step_s, s.max_steps, STATE_BOUNDS)
    ends, iterations = {}, {}
    for tol in (None, 0.3):
        x_end, c = np.zeros((1, 24)), np.zeros(4)
        r = integ.bdf(*args, x_end, c, np.zeros((0, 3)), tol)
        assert r[0] == integ.SUCCESS
        ends[tol], iterations[tol] = x_end[0], c[1]
    assert iterations[0.3] < 0.9 * iterations[None]
    weights = s.atol_vector() + s.rtol * np.abs(ends[None])
    assert np.max(np.abs(ends[0.3] - ends[None]) / weights) < 100.0
