"""Static braking (Hardin et al. 2004, Methods): find the muscle activations of the driver's
minimal-effort braking posture.

"Initial conditions were obtained by performing a 4-s simulation of static braking without
vehicle deceleration. Suitable static muscle stimulation levels were found by minimizing the
sum of the six muscle activation levels, while requiring a final steady state with pedal force
of 400 N and a distance between heel and toepan of 5 cm."

One evaluation is one 4 s simulation from the design posture with constant activations. Its
end state must be steady: joint and CE speeds below thresholds over the last ``steady_window``.
With smooth Coulomb friction nothing is ever exactly at rest (friction is viscous at low slip
speed, so the body creeps); the thresholds are set by the crash's time scale: at 0.02 rad/s the
posture drifts by 0.004 rad (0.2 deg) in the 0.19 s between the end of braking and the peak
forces, negligible against the crash motion.

Two routes minimise sum(a) subject to F_FF = 400 N, heel gap = 5 cm and steadiness:

* ``annealing``: simulated annealing as the paper did (Goffe et al. 1994), here
  ``scipy.optimize.dual_annealing`` with an explicit seed, on a penalised objective, followed by
  a gradient polish of the constraints;
* ``gradient`` (the default, faster): SLSQP with finite-difference derivatives of the same
  simulations, computed in parallel threads (the compiled simulation releases the GIL).

Studies warm-start each optimisation from neighbouring optima (:func:`optimise_active_set`:
damped Newton on the two targets in two active muscles, KKT-checked), with SLSQP as the fallback.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from footwell.model.schema import MUSCLE_NAMES
from footwell.simulation import Scenario, SolverOptions, design_state, make_inputs, run_integrator

NMUS = len(MUSCLE_NAMES)


@dataclass(frozen=True)
class BrakingTargets:
    """The paper's pre-impact targets and the steady-state thresholds."""

    forefoot_force_N: float = 400.0  # Mazzae et al. 1999, via the paper
    heel_gap_m: float = 0.05  # paper
    duration_s: float = 4.0  # paper
    steady_window_s: float = 0.5
    max_joint_speed: float = 0.02  # rad/s (angles) and m/s (hip position)
    max_ce_speed: float = 0.02  # L_CEopt/s, active muscles
    force_tolerance_N: float = 1.0
    gap_tolerance_m: float = 0.0005


#: integrator settings of the braking simulations: variable-order BDF/NDF with the analytic
#: Jacobian (numerics/integrators.bdf). rtol 3e-6, as tight as the crash's: the optimiser
#: differentiates these runs by finite differences, and the crash peaks depend on the end state
#: (benchmarks/tolerance_scan.py, with the crash then at 1e-5: braking at 1e-5 moved a peak by
#: 9.6e-4 under 100x tighter tolerances; at 3e-6 the braking state's share of a peak's change was
#: 1.3e-5). The Newton iteration stops at 0.3
#: of the error weights, CVODE's order (nlscoef 0.1 of its local error test) rather than
#: scipy's sqrt(rtol) = 1.7e-3: a quarter fewer evaluations, and the crash peaks still move by
#: less than 1e-3 under 100x tighter tolerances (docs/performance.md, sixth round)
BRAKING_SOLVER = SolverOptions(method="bdf", pre_impact_method="bdf", rtol=3e-6, atol=3e-8, max_step_s=0.05, output_interval_s=0.05,
                               jacobian_reuse=20, newton_tol=0.3)


@dataclass
class BrakingEvaluation:
    """Outcome of one static-braking simulation."""

    activations: np.ndarray
    end_state: np.ndarray
    forefoot_force_N: float
    heel_gap_m: float
    rearfoot_force_N: float
    max_joint_speed: float
    max_ce_speed: float
    steady: bool
    ok: bool
    message: str
    forefoot_gap_m: float = math.nan

    def residuals(self, targets: BrakingTargets) -> np.ndarray:
        """Normalised constraint residuals (force / 400 N, gap / 5 cm).

        Where the forefoot has lifted off the toepan the force residual would be a flat -1, whose
        zero gradient stalls the optimiser (SLSQP's 'singular matrix C'); there it continues as
        -1 - clearance / 1 cm, which is continuous at contact and points back to the toepan."""
        f = (self.forefoot_force_N - targets.forefoot_force_N) / targets.forefoot_force_N
        if self.forefoot_force_N <= 0.0 and math.isfinite(self.forefoot_gap_m) and self.forefoot_gap_m > 0.0:
            f = -1.0 - self.forefoot_gap_m / 0.01
        return np.array([f, (self.heel_gap_m - targets.heel_gap_m) / targets.heel_gap_m])


def simulate_braking(model, activations: np.ndarray, x0: np.ndarray, targets: BrakingTargets = BrakingTargets(),
                     solver: SolverOptions = BRAKING_SOLVER) -> BrakingEvaluation:
    """One static-braking simulation (no crash) from x0 with constant activations."""
    from footwell.numerics.integrators import STATUS_TEXT, SUCCESS
    from footwell.numerics.rhs import OUT, outputs_along

    a = np.clip(np.asarray(activations, float), 0.0, 1.0)
    sc = Scenario(name="braking", activations=dict(zip(MUSCLE_NAMES, a)), initial_state=x0, pulse=None)
    inp = make_inputs(model, sc, x0)
    T = targets.duration_s
    t_out = np.linspace(T - targets.steady_window_s, T, 6)
    x_out = np.zeros((t_out.size, x0.size))
    atol = solver.atol_vector()
    A = model.arrays
    code, n, *_ = run_integrator(solver.method, A, inp, solver, atol, x0, 0.0, T, t_out, x_out)
    if code != SUCCESS or n < t_out.size:
        return BrakingEvaluation(a, x_out[max(n - 1, 0)], math.nan, math.nan, math.nan, math.inf, math.inf, False, False, STATUS_TEXT[code])
    out = outputs_along(t_out, x_out, A, inp)
    end = out[-1]
    qd = np.abs(x_out[:, 9:18]).max()
    active = a > 0.0
    vce = np.abs(out[:, OUT["vce_glutei_lceopt_per_s"] : OUT["vce_glutei_lceopt_per_s"] + NMUS][:, active]).max() if active.any() else 0.0
    steady = qd <= targets.max_joint_speed and vce <= targets.max_ce_speed
    return BrakingEvaluation(
        a, x_out[-1].copy(), float(end[OUT["F_FF_N"]]), float(end[OUT["heel_gap_r_m"]]), float(end[OUT["F_RF_N"]]),
        float(qd), float(vce), bool(steady), True, "steady" if steady else "not steady", float(end[OUT["forefoot_gap_r_m"]]),
    )


@dataclass
class BrakingOptimum:
    """The minimal-effort braking activations and how they were found."""

    route: str
    activations: dict
    evaluation: BrakingEvaluation
    evaluations: int
    wall_s: float
    success: bool
    message: str
    seed: int | None = None
    start_state: np.ndarray | None = None
    history: list = field(default_factory=list)
    #: False when SLSQP stopped at its iteration limit (its answer may meet the targets but is
    #: not a converged optimum); True for the other routes and for SLSQP's stall rule
    converged: bool = True

    def constraint_residuals(self, targets: BrakingTargets) -> dict:
        e = self.evaluation
        return {
            "forefoot_force_N": e.forefoot_force_N - targets.forefoot_force_N,
            "heel_gap_m": e.heel_gap_m - targets.heel_gap_m,
            "max_joint_speed": e.max_joint_speed,
            "max_ce_speed": e.max_ce_speed,
        }


def simulated_activations(evaluation: BrakingEvaluation) -> dict:
    """The activations by muscle name that ``evaluation``'s braking simulation ran with: an
    optimum reports these, not the optimiser's iterate. The evaluator simulates each iterate
    rounded to 12 decimals (its cache key), so the reported optimum is the one whose braking was
    checked and whose end state the crashes start from. The iterate's own last digits depend on
    the CPU and the libraries' builds (another machine's SLSQP gave a hamstrings activation of
    1.7e-16 instead of 5.1e-16), and the crashes amplify them to about 1e-4 in MN's F_RF; the
    rounded values are the same wherever the optimisers agree to 12 decimals, and the compiled
    simulations give the same bits on another CPU (docs/reproduction.md, section 7)."""
    return dict(zip(MUSCLE_NAMES, map(float, evaluation.activations)))


class _Evaluator:
    """Caches braking simulations by activation vector and counts them. Each vector is
    clipped to [0, 1] and rounded to 12 decimals (the cache key), and that is what is simulated."""

    def __init__(self, model, x0, targets, solver, threads: int, cache: dict | None = None):
        self.model, self.x0, self.targets, self.solver = model, x0, targets, solver
        # a cache shared by several optimisations of the same problem (same model, x0, targets and solver)
        self.cache: dict[tuple, BrakingEvaluation] = {} if cache is None else cache
        self.count = 0
        self.pool = ThreadPoolExecutor(max_workers=threads) if threads > 1 else None

    def __call__(self, a) -> BrakingEvaluation:
        key = tuple(np.round(np.clip(np.asarray(a, float), 0.0, 1.0), 12))
        hit = self.cache.get(key)
        if hit is None:
            hit = simulate_braking(self.model, np.array(key), self.x0, self.targets, self.solver)
            self.cache[key] = hit
            self.count += 1
        return hit

    def many(self, points: list) -> list:
        if self.pool is None:
            return [self(p) for p in points]
        return list(self.pool.map(self, points))

    def close(self):
        if self.pool is not None:
            self.pool.shutdown()


def _constraint_vectors(ev: BrakingEvaluation, targets: BrakingTargets) -> tuple[np.ndarray, np.ndarray]:
    if not ev.ok:
        return np.array([10.0, 10.0]), np.array([-10.0])
    eq = ev.residuals(targets)
    # the optimiser keeps a 10 % margin so that the steady-state check passes, not just touches
    ineq = np.array([1.0 - ev.max_joint_speed / (0.9 * targets.max_joint_speed)])
    return eq, ineq


def optimise_gradient(model, targets: BrakingTargets = BrakingTargets(), x0=None, start=None,
                      solver: SolverOptions = BRAKING_SOLVER, threads: int = 2, max_iter: int = 60,
                      fd_step: float = 1e-4, progress=None, stall_tol: float = 1e-5, stall_iterations: int = 3,
                      cache: dict | None = None) -> BrakingOptimum:
    """SLSQP on sum(a) with the braking constraints; derivatives by parallel finite differences.

    Stops early when the iterates are feasible and the best feasible sum of activations has not
    improved by ``stall_tol`` over ``stall_iterations`` iterations: where the steadiness
    constraint is active (a non-smooth maximum over joints and times) SLSQP otherwise creeps on
    in the fifth decimal for hundreds of simulations. The answer is the best feasible iterate.
    ``start``: the first guess (a neighbouring optimum warm-starts it). ``cache``: simulations
    already run on the same problem (a dict shared with :func:`optimise_active_set`), reused
    where SLSQP asks for the same activations; only new simulations are counted."""
    from scipy.optimize import minimize

    x0 = design_state(model) if x0 is None else np.asarray(x0, float)
    start = np.array([0.1, 0.0, 0.0, 0.1, 0.2, 0.1]) if start is None else np.asarray(start, float)
    ev = _Evaluator(model, x0, targets, solver, threads, cache)
    t0 = time.perf_counter()
    jac_cache: dict = {}

    def fd(a):
        key = tuple(np.round(a, 12))
        if key not in jac_cache:
            pts = [np.asarray(a, float)]
            for i in range(NMUS):
                p = np.array(a, float)
                h = fd_step if p[i] + fd_step <= 1.0 else -fd_step
                p[i] += h
                pts.append(p)
            res = ev.many(pts)
            base_eq, base_in = _constraint_vectors(res[0], targets)
            J_eq = np.zeros((2, NMUS))
            J_in = np.zeros((1, NMUS))
            for i in range(NMUS):
                h = pts[i + 1][i] - pts[0][i]
                e_eq, e_in = _constraint_vectors(res[i + 1], targets)
                J_eq[:, i] = (e_eq - base_eq) / h
                J_in[:, i] = (e_in - base_in) / h
            jac_cache[key] = (J_eq, J_in)
            if progress:
                e0 = res[0]
                progress(f"  gradient route: {ev.count:4d} simulations, sum(a) = {np.sum(a):.4f}, "
                         f"F_FF = {e0.forefoot_force_N:7.1f} N, gap = {100 * e0.heel_gap_m:5.2f} cm")
        return jac_cache[key]

    best: list = []  # (sum, activations) of the best feasible iterate
    history: list = []

    def watch(a):
        a = np.clip(np.asarray(a, float), 0.0, 1.0)
        if _feasible(ev(a), targets) and (not best or np.sum(a) < best[0][0]):
            best[:] = [(float(np.sum(a)), a.copy())]
        history.append(best[0][0] if best else math.inf)
        if len(history) > stall_iterations and math.isfinite(history[-1]) and history[-1 - stall_iterations] - history[-1] < stall_tol:
            raise StopIteration

    cons = [
        {"type": "eq", "fun": lambda a: _constraint_vectors(ev(a), targets)[0], "jac": lambda a: fd(a)[0]},
        {"type": "ineq", "fun": lambda a: _constraint_vectors(ev(a), targets)[1], "jac": lambda a: fd(a)[1]},
    ]
    try:
        r = minimize(lambda a: float(np.sum(a)), start, jac=lambda a: np.ones(NMUS), method="SLSQP", callback=watch,
                     bounds=[(0.0, 1.0)] * NMUS, constraints=cons, options={"maxiter": max_iter, "ftol": 1e-9})
    finally:
        ev.close()
    a = np.clip(r.x, 0.0, 1.0)
    if best and (not _feasible(ev(a), targets) or best[0][0] < np.sum(a)):
        a = best[0][1]
    stalled = "raised `StopIteration`" in str(r.message)
    best_ev = ev(a)
    ok = _feasible(best_ev, targets)
    msg = ("SLSQP: stopped, the best feasible sum of activations improved by less than "
           f"{stall_tol:g} over {stall_iterations} iterations") if stalled else f"SLSQP: {r.message}"
    msg += "" if ok else "; constraints not met within tolerance"
    return BrakingOptimum("gradient", simulated_activations(best_ev), best_ev, ev.count, time.perf_counter() - t0,
                          bool(ok), msg, None, x0, converged=stalled or r.status != 9)  # 9: SLSQP's iteration limit


def warm_active_set(neighbour: dict) -> list[int] | None:
    """The two muscles a warm start tries as the active set, from a neighbouring optimum: its
    active muscles (activation above 1e-4) when there are two, as many as there are equality
    targets; when there are more (a hip muscle or two helped there), its two most activated
    ones, which are those the two targets need most (ties to the first in MUSCLE_NAMES). None
    when fewer than two are active."""
    acts = [float(neighbour.get(m, 0.0)) for m in MUSCLE_NAMES]
    active = [i for i, v in enumerate(acts) if v > 1e-4]
    if len(active) < 2:
        return None
    if len(active) > 2:
        active = sorted(sorted(active, key=lambda i: -acts[i])[:2])
    return active


def optimise_active_set(model, targets: BrakingTargets, neighbour: dict, x0=None, solver: SolverOptions = BRAKING_SOLVER,
                        threads: int = 1, fd_step: float = 1e-4, max_newton: int = 12, max_step: float = 0.05,
                        max_lift_offs: int = 2, cache: dict | None = None, others: tuple = (), max_attempts: int = 2,
                        reasons: list | None = None) -> BrakingOptimum | None:
    """The braking optimum near a neighbour's, on two active muscles (a warm start for
    studies). Returns None when it does not apply or does not succeed; the caller then runs SLSQP.

    Each candidate active set is :func:`warm_active_set`'s of a neighbouring optimum:
    ``neighbour``'s first, then those of ``others`` (further neighbours, nearest first), at most
    ``max_attempts`` in all. Two muscles already tried are tried again from another neighbour's
    values only if the forefoot never reached the toepan from the first. With exactly
    two muscles, as many as there are equality targets (pedal force and heel gap), the
    minimal-sum optimum on that active set is the solution of the two targets in those two
    activations, started from that neighbour's values of them (the other four at zero). It is
    found by a damped Newton method:

    * the 2 x 2 Jacobian by forward differences (two simulations) at the start, then updated by
      Broyden's secant rule from each step (no simulation), and again by differences after a
      step that did not reduce the residual or that put the forefoot on or off the toepan;
    * steps at most ``max_step`` in any activation, halved until the residual's norm decreases
      (one simulation per trial);
    * it gives up after ``max_lift_offs`` trial points from a pressing foot have lifted the
      forefoot off the toepan: then the two muscles cannot reach the targets there (in the
      paper-uncertainty study SLSQP's optimum then nearly always used a hip muscle as well),
      and SLSQP's fallback is cheaper than searching on.

    At the solution the Karush-Kuhn-Tucker conditions are checked with all six muscles'
    finite-difference derivatives there (six simulations): the multipliers lambda of
    1 = lambda^T dc/da_A, and a non-negative reduced cost 1 - lambda^T dc/da_j for every inactive
    muscle j (raising it from zero must not pay), plus the steadiness margin SLSQP keeps. So the
    answer is the KKT point SLSQP converges to, in 11-16 simulations instead of 40-70.

    ``cache``: a dict of simulations shared with the fallback (:func:`optimise_gradient`);
    ``reasons``: a list to which the reason each candidate failed is appended. The evaluations
    reported count every candidate's simulations."""
    x0 = design_state(model) if x0 is None else np.asarray(x0, float)
    ev = _Evaluator(model, x0, targets, solver, threads, cache)
    t0 = time.perf_counter()
    pressed: dict = {}  # active sets tried -> whether the foot pressed on the toepan at some iterate
    attempts = 0
    try:
        for k, nb in enumerate((neighbour, *others)):
            pair = warm_active_set(nb) if nb is not None else None
            if pair is None or pressed.get(tuple(pair), False) or attempts >= max_attempts:
                continue
            attempts += 1
            a, e, why, on = _active_set_newton(ev, targets, pair, nb, fd_step, max_newton, max_step, max_lift_offs)
            pressed[tuple(pair)] = on
            names = ", ".join(MUSCLE_NAMES[i] for i in pair)
            if why is None:
                src = "a neighbour's optimum" if k == 0 else f"neighbour {k + 1}'s optimum"
                msg = f"active-set Newton from {src} ({names}); KKT conditions hold"
                return BrakingOptimum("active set", simulated_activations(e), e, ev.count, time.perf_counter() - t0, True, msg,
                                      None, x0)
            if reasons is not None:
                reasons.append(f"warm active set ({names}) failed: {why}")
    finally:
        ev.close()
    if not attempts and reasons is not None:
        reasons.append("no neighbour with two or more active muscles")
    return None


def _active_set_newton(ev: _Evaluator, targets: BrakingTargets, active: list, neighbour: dict, fd_step: float, max_newton: int,
                       max_step: float, max_lift_offs: int) -> tuple[np.ndarray, BrakingEvaluation | None, str | None, bool]:
    """optimise_active_set on one active set: (activations, their evaluation, None, True) at a
    KKT point, else (last activations, None, why not, whether the forefoot pressed on the toepan
    at some iterate)."""

    def converged(r):
        return abs(r[0]) * targets.forefoot_force_N < 1e-3 and abs(r[1]) * targets.heel_gap_m < 1e-7

    def fd_columns(a, r, cols):
        pts = []
        for i in cols:
            p = a.copy()
            p[i] += fd_step if p[i] + fd_step <= 1.0 else -fd_step
            pts.append(p)
        res = ev.many(pts)
        if not all(x.ok for x in res):
            return None
        return np.array([(res[k].residuals(targets) - r) / (pts[k][i] - a[i]) for k, i in enumerate(cols)]).T

    a = np.zeros(NMUS)
    for i in active:
        a[i] = neighbour[MUSCLE_NAMES[i]]
    e = ev(a)
    if not e.ok:
        return a, None, f"the simulation failed ({e.message})", False
    on = e.forefoot_force_N > 0.0
    r = e.residuals(targets)
    J = None  # the 2 x 2 Jacobian of the residuals in the two activations
    lift_offs = 0
    for _ in range(max_newton):
        if converged(r):
            break
        fresh = J is None
        if fresh:
            J = fd_columns(a, r, active)
            if J is None:
                return a, None, "a simulation failed", on
        try:
            step = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError:
            return a, None, "singular Jacobian", on
        if not np.all(np.isfinite(step)):
            return a, None, "singular Jacobian", on
        scale = min(1.0, max_step / max(float(np.abs(step).max()), 1e-300))
        accepted = False
        for _halving in range(5):
            trial = a.copy()
            trial[active] += scale * step
            scale /= 2.0
            if np.any(trial < 0.0) or np.any(trial > 1.0):
                continue
            et = ev(trial)
            if not et.ok:
                continue
            rt = et.residuals(targets)
            if np.linalg.norm(rt) < np.linalg.norm(r):
                accepted = True
                break
            if e.forefoot_force_N > 0.0 and et.forefoot_force_N <= 0.0:
                lift_offs += 1
                if lift_offs >= max_lift_offs:
                    return a, None, f"the forefoot lifts off the toepan (F_FF = {e.forefoot_force_N:.1f} N, heel gap {100 * e.heel_gap_m:.2f} cm)", on
        if not accepted:
            if fresh:  # not even along a fresh Newton direction
                return a, None, "no step reduces the residual", on
            J = None  # the secant Jacobian misled: differences again from here
            continue
        s = trial[active] - a[active]
        if (e.forefoot_force_N > 0.0) != (et.forefoot_force_N > 0.0):
            J = None  # onto or off the toepan: the residual's slope changes
        elif np.abs(s).max() >= fd_step:  # (a shorter secant would be mostly the simulations' noise)
            J = J + np.outer((rt - r) - J @ s, s) / (s @ s)
        a, e, r = trial, et, rt
        on = on or e.forefoot_force_N > 0.0
    else:
        return a, None, f"no convergence in {max_newton} Newton steps", on
    eq0, ineq0 = _constraint_vectors(e, targets)
    if not _feasible(e, targets) or ineq0[0] < 0.0:
        return a, None, (f"not steady with SLSQP's 10 % margin (joint speed {e.max_joint_speed:.4f}, CE speed "
                         f"{e.max_ce_speed:.4f})"), on
    # KKT: derivatives of the two targets in every activation at the solution
    G = fd_columns(a, eq0, range(NMUS))  # (2, 6)
    if G is None:
        return a, None, "a simulation failed", on
    try:
        lam = np.linalg.solve(G[:, active].T, np.ones(2))
    except np.linalg.LinAlgError:
        return a, None, "singular Jacobian at the solution", on
    for j in range(NMUS):
        if j not in active and 1.0 - lam @ G[:, j] < -1e-6:
            return a, None, f"KKT: raising {MUSCLE_NAMES[j]} pays (reduced cost {1.0 - lam @ G[:, j]:.3g})", on
    return a, e, None, True


def _feasible(e: BrakingEvaluation, t: BrakingTargets) -> bool:
    return (e.ok and abs(e.forefoot_force_N - t.forefoot_force_N) <= t.force_tolerance_N
            and abs(e.heel_gap_m - t.heel_gap_m) <= t.gap_tolerance_m and e.steady)


def optimise_annealing(model, targets: BrakingTargets = BrakingTargets(), x0=None, seed: int = 2004,
                       maxfun: int = 1500, solver: SolverOptions = BRAKING_SOLVER, threads: int = 2,
                       penalty: float = 100.0, progress=None) -> BrakingOptimum:
    """Simulated annealing (scipy.optimize.dual_annealing, seeded) on a penalised objective,
    then a gradient polish so that the constraints hold exactly."""
    from scipy.optimize import dual_annealing

    x0 = design_state(model) if x0 is None else np.asarray(x0, float)
    ev = _Evaluator(model, x0, targets, solver, 1)
    t0 = time.perf_counter()

    def objective(a):
        e = ev(a)
        if not e.ok:
            return 1e3
        eq, ineq = _constraint_vectors(e, targets)
        return float(np.sum(a) + penalty * (np.sum(eq**2) + np.sum(np.minimum(ineq, 0.0) ** 2)))

    def cb(x, f, context):
        if progress and ev.count % 100 < 5:
            progress(f"  annealing route: {ev.count:5d} simulations, best penalised objective {f:.4f}")
        return False

    r = dual_annealing(objective, bounds=[(0.0, 1.0)] * NMUS, seed=seed, maxfun=maxfun, callback=cb,
                       minimizer_kwargs={"method": "L-BFGS-B", "options": {"maxfun": 200}})
    ev.close()
    n_anneal = ev.count
    polish = optimise_gradient(model, targets, x0, start=np.clip(r.x, 0, 1), solver=solver, threads=threads, progress=progress)
    out = BrakingOptimum("annealing", polish.activations, polish.evaluation, n_anneal + polish.evaluations,
                         time.perf_counter() - t0, polish.success,
                         f"dual_annealing: {r.message[0] if isinstance(r.message, list) else r.message}; polish: {polish.message}", seed, x0,
                         converged=polish.converged)
    return out
