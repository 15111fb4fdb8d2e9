"""One simulation: a model and a scenario in, a result object with status and time series out.

>>> from footwell.model.model import load_model
>>> from footwell.simulation import Scenario, simulate
>>> model = load_model()
>>> result = simulate(model, Scenario(activations=None, end_time_s=0.05))
>>> result.status
'success'

Inputs (:class:`Scenario`, :class:`SolverOptions`) and results (:class:`SimulationResult`) are
plain data and pickle cleanly, so batches can run in other processes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Mapping

import numpy as np

from footwell import __version__
from footwell.model.assembly import design_posture_q
from footwell.model.layout import COORDINATE_NAMES, NMUS, NQ, NX, STATE_NAMES
from footwell.model.schema import MUSCLE_NAMES
from footwell.physics.activation_dynamics import ACTIVATION_GRID_S, ActivationDynamics, ExcitationHistory, activation_table
from footwell.physics.skeleton_gait2d import frames_python as frames, point_world_python as point_world
from footwell.physics.vehicle_pulse import Pulse

METHODS = ("bdf", "auto", "bs32", "dopri5", "ros34pw2")


@dataclass(frozen=True)
class SolverOptions:
    """Integrator settings. ``atol`` applies to the positions, angles and CE lengths (m, rad,
    L_CEopt) and, unless ``atol_velocity`` is given, to the velocities (m/s, rad/s) too.
    Outputs are sampled every ``output_interval_s``.

    ``method``: one of :data:`METHODS` (``bdf``, the default: variable-order BDF/NDF with the
    analytic Jacobian; ``auto``: BS3 and ROS34PW2 switched by stiffness; see
    footwell.numerics.integrators and docs/performance.md). When the scenario has a crash pulse, the part before the
    impact (steady braking in a car moving at constant speed: smooth, and stiff through the
    sticky friction) is integrated by ``pre_impact_method`` and the integration restarts at
    the impact, where the pulse's kink would otherwise fall inside a step. The crash and
    braking experiments use their own settings (CRASH_SOLVER, BRAKING_SOLVER)."""

    method: str = "bdf"
    pre_impact_method: str = "bdf"
    rtol: float = 1e-6
    atol: float = 1e-8
    #: absolute tolerance of the velocities (None: atol); see CRASH_SOLVER for why it may be looser
    atol_velocity: float | None = None
    #: absolute tolerance (rad/s) of the left (non-braking) leg's hip, knee and ankle angular
    #: velocities alone (None: as the other velocities). Not in the paper and off by default: a
    #: looser one saves crash evaluations but leaves the left leg's own peaks less accurate
    #: (docs/performance.md, "A tolerance per leg")
    atol_velocity_left_leg: float | None = None
    max_step_s: float = 0.01
    max_steps: int = 1_000_000
    output_interval_s: float = 1e-4
    jacobian_reuse: int = 20
    #: method bdf: the Newton iteration's tolerance in units of the error weights (None: scipy's
    #: rule, min(0.03, sqrt(rtol))); see footwell.numerics.integrators.bdf_newton_tol
    newton_tol: float | None = None

    def tightened(self, factor: float) -> "SolverOptions":
        """The same options with both tolerances divided by ``factor``."""
        return replace(self, rtol=self.rtol / factor, atol=self.atol / factor,
                       atol_velocity=None if self.atol_velocity is None else self.atol_velocity / factor,
                       atol_velocity_left_leg=None if self.atol_velocity_left_leg is None else self.atol_velocity_left_leg / factor)

    def atol_vector(self) -> np.ndarray:
        """The absolute tolerance of every state component (NX,)."""
        a = np.full(NX, self.atol)
        if self.atol_velocity is not None:
            a[NQ : 2 * NQ] = self.atol_velocity
        if self.atol_velocity_left_leg is not None:
            a[LEFT_LEG_VELOCITY_STATES] = self.atol_velocity_left_leg
        return a


#: the state indices of the left leg's hip, knee and ankle angular velocities
#: (SolverOptions.atol_velocity_left_leg)
LEFT_LEG_VELOCITY_STATES = np.array([STATE_NAMES.index(n) for n in ("qd_hip_l", "qd_knee_l", "qd_ankle_l")])


#: physical bounds on the state beyond which a run is stopped as blown up (|x_i| <= bound)
STATE_BOUNDS = np.array([100.0, 100.0] + [50.0] * 7 + [500.0] * 9 + [10.0] * 6)


@dataclass(frozen=True)
class Scenario:
    """What to simulate.

    ``activations``: activation (0-1) of each right-leg muscle by name, missing names 0;
    ``None`` means the model has no muscles at all (the paper's NM). ``initial_state``: the
    24 states (default: the vehicle file's design posture at rest, CE lengths at SEE slack).
    ``pulse``: the crash pulse (None: no crash, the car stands still) starting at
    ``impact_time_s``. Belts act only when ``belts`` is true; their rest lengths are the
    anchor-to-attachment distances in the initial posture plus the parameter files' slack.

    ``excitation`` (not in the paper): a time history of the six muscles' neural excitation
    (:class:`~footwell.physics.activation_dynamics.ExcitationHistory`); None means the
    constant ``activations``. ``activation_dynamics``: the first-order law from excitation to
    activation (None: activation equals excitation). With both None the activations are
    constant, as in the paper. With dynamics, the activation starts at ``initial_activations``
    (default: the excitation at the start, i.e. steady).
    """

    name: str = "scenario"
    activations: Mapping[str, float] | None = None
    initial_state: np.ndarray | None = None
    pulse: Pulse | None = None
    impact_time_s: float = 0.064
    start_time_s: float = 0.0
    end_time_s: float = 0.3
    belts: bool = True
    solver: SolverOptions = field(default_factory=SolverOptions)
    excitation: ExcitationHistory | None = None
    activation_dynamics: ActivationDynamics | None = None
    initial_activations: Mapping[str, float] | None = None
    #: spacing of the activation table (s); halving it is the table's convergence check
    activation_grid_s: float = ACTIVATION_GRID_S
    #: (not in the paper) a measured toepan intrusion from a test file
    #: (:class:`~footwell.physics.intrusion.MeasuredIntrusion`), which replaces the intrusion
    #: file's analytic profiles; None: those profiles, when the intrusion file enables them
    intrusion: object = None

    def intrusion_table(self, params):
        """The (times, values, rates) table of the toepan and floorpan motion relative to the car
        (physics/intrusion.py), timed from the impact; empty (0 rows) without a crash pulse, or
        when neither ``intrusion`` nor the intrusion file moves a surface."""
        from footwell.physics.intrusion import NCOL, intrusion_enabled, intrusion_table

        if self.pulse is None or (self.intrusion is None and not intrusion_enabled(params)):
            return np.zeros(0), np.zeros((0, NCOL)), np.zeros((0, NCOL))
        return intrusion_table(params, float(self.impact_time_s), self.intrusion)

    def activation_table(self):
        """The (times, a_after, da_after, a_before, da_before) table of the state derivative;
        with neither an excitation history nor dynamics, empty (the constant activations)."""
        if self.activations is None or (self.excitation is None and self.activation_dynamics is None):
            return (np.zeros(0), np.zeros((0, NMUS)), np.zeros((0, NMUS)), np.zeros((0, NMUS)), np.zeros((0, NMUS)))
        hist = self.excitation or ExcitationHistory(np.array([self.start_time_s]), self.activation_vector()[None, :])
        a0 = None
        if self.initial_activations is not None:
            a0 = np.array([float(self.initial_activations.get(m, 0.0)) for m in MUSCLE_NAMES])
        if hist.is_constant and np.array_equal(hist.u[0], self.activation_vector()) and (a0 is None or np.array_equal(a0, hist.u[0])):
            # a steady start under constant excitation: the activation stays the constant exactly
            return (np.zeros(0), np.zeros((0, NMUS)), np.zeros((0, NMUS)), np.zeros((0, NMUS)), np.zeros((0, NMUS)))
        return activation_table(hist, self.activation_dynamics, float(self.start_time_s), float(self.end_time_s), a0=a0,
                                grid_s=self.activation_grid_s)

    def activation_vector(self) -> np.ndarray:
        a = np.zeros(NMUS)
        if self.activations is not None:
            for k, name in enumerate(MUSCLE_NAMES):
                a[k] = float(self.activations.get(name, 0.0))
        return a


def muscle_tendon_lengths(model, q: np.ndarray) -> np.ndarray:
    """Muscle-tendon lengths (m) of the six muscles at the generalised coordinates q."""
    A = model.arrays
    return A.mus_lmuscle - ((np.asarray(q)[3:6] - A.mus_qref)[None, :] * A.mus_ma).sum(axis=1)


def lce_at_see_slack(model, q: np.ndarray) -> np.ndarray:
    """Normalised CE lengths at which every SEE is exactly at its slack length (MX start)."""
    A = model.arrays
    return (muscle_tendon_lengths(model, q) - A.mus_lslack) / A.mus_lceopt


def design_state(model) -> np.ndarray:
    """The vehicle file's design posture at rest, CE lengths at SEE slack."""
    x = np.zeros(NX)
    x[:NQ] = design_posture_q(model.params["vehicle"])
    x[2 * NQ :] = lce_at_see_slack(model, x[:NQ])
    return x


def belt_rest_lengths(model, x: np.ndarray) -> np.ndarray:
    """Rest length of lap and shoulder belt: anchor-to-attachment distance in posture x plus slack."""
    A = model.arrays
    theta, omega, origin, _ = frames(np.asarray(x[:NQ], float), np.zeros(NQ), A.joint_offset)
    slack = [model.params["contact"]["belts"][b]["slack_m"] for b in ("lap", "shoulder")]
    out = np.empty(2)
    for b in range(2):
        px, py = point_world(0, A.belt_attach[b, 0], A.belt_attach[b, 1], theta, origin)
        out[b] = math.hypot(A.belt_anchor[b, 0] - px, A.belt_anchor[b, 1] - py) + slack[b]
    return out


def make_inputs(model, scenario: Scenario, x0: np.ndarray):
    """The numeric :data:`~footwell.numerics.rhs.Inputs` of a scenario."""
    from footwell.numerics.rhs import Inputs

    pulse = scenario.pulse
    if pulse is None:
        acc = np.zeros(2)
        dt = 1.0
        t0 = 1e30
        vel = np.zeros(2)
        disp = np.zeros(2)
    else:
        acc = pulse.accel_m_per_s2
        dt = pulse.dt_s
        t0 = scenario.impact_time_s
        vel = pulse.velocity_m_per_s()
        disp = pulse.displacement_m()
    tab = tuple(np.ascontiguousarray(v, float) for v in scenario.activation_table())
    intr = tuple(np.ascontiguousarray(v, float) for v in scenario.intrusion_table(model.params))
    if intr[0].size == 0:
        # off: the knot times None, a type of their own, compiled without intrusion's code (the
        # empty values and rates stay arrays: with every off option's table None, numba's code
        # for the BDF integrator's calls came out 45 % slower, docs/performance.md fifth round)
        intr = (None,) + intr[1:]
    rest = belt_rest_lengths(model, x0)
    return Inputs(
        scenario.activation_vector(),
        scenario.activations is not None,
        bool(scenario.belts and pulse is not None),
        rest,
        float(t0),
        float(dt),
        np.ascontiguousarray(acc, float),
        np.ascontiguousarray(vel, float),
        np.ascontiguousarray(disp, float),
        *tab,
        *intr,
        *restraint_inputs(model, rest, float(t0)),
    )


def belt_stiffness(model, rest: np.ndarray) -> np.ndarray:
    """The paper's belt stiffnesses k = F_ref / (elongation L0) (N/m), lap and shoulder, for rest lengths L0 (m)."""
    A = model.arrays
    return A.belt_ref_force / (A.belt_strain_at_ref * np.asarray(rest, float))


def restraint_inputs(model, rest: np.ndarray, t_impact: float) -> tuple:
    """The restraint options' fields of :data:`~footwell.numerics.rhs.Inputs` (issue 13), from the
    restraints parameter file: (belt_damping_on, belt_damping, pretension_on, pretension_pull_in,
    pretension_t_fire, pretension_duration, limiter_on, belt_force_limit); belt_force_limit is
    None when no option is on.

    Belt damping c = 2 zeta sqrt(k m_HAT) per belt (N s/m), k the paper's stiffness at the rest
    length ``rest`` and m_HAT the HAT segment's mass; the pretensioner fires at ``t_impact`` plus
    its fire_after_impact_s; a belt without a load limiter has the plateau inf. A pull-in as long
    as the belt is an input error."""
    from footwell.errors import FootwellInputError, Problem

    R = model.params["restraints"]
    bd, pt, ll = R["belt_damping"], R["pretensioner"], R["load_limiter"]
    rest = np.asarray(rest, float)
    damping = np.zeros(2)
    if bd["enabled"]:
        k = belt_stiffness(model, np.where(rest > 0.0, rest, 1.0))
        damping = 2.0 * bd["damping_ratio"] * np.sqrt(k * float(model.arrays.seg_mass[0]))
    pull = np.array([pt["lap_pull_in_m"], pt["shoulder_pull_in_m"]], dtype=np.float64)
    if pt["enabled"]:
        for b, name in enumerate(("lap", "shoulder")):
            if rest[b] > 0.0 and pull[b] >= rest[b]:
                where = "parameter overrides" if model.overrides else model.files["restraints"]
                raise FootwellInputError([Problem(where, f"the pretensioner's {name} pull-in {pull[b]:g} m is not shorter than the {name} belt's "
                                                  f"rest length {rest[b]:.4f} m (the anchor-to-attachment distance plus contact.belts.{name}.slack_m); "
                                                  f"allowed: a pull-in below {rest[b]:.4f} m", key=f"restraints.pretensioner.{name}_pull_in_m")])
    limit = np.array([ll["lap_force_N"] if ll["lap_limited"] else math.inf, ll["shoulder_force_N"]], dtype=np.float64)
    if not (bd["enabled"] or pt["enabled"] or ll["enabled"]):
        # none on: the plateaus None, a type of their own, so that numba compiles the paper's
        # belts without the options' code (numerics/rhs.py belt_tension_now)
        limit = None
    return (bool(bd["enabled"]), np.ascontiguousarray(damping, float), bool(pt["enabled"]), pull,
            float(t_impact + pt["fire_after_impact_s"]), float(pt["duration_s"]), bool(ll["enabled"]), limit)


@dataclass
class SimulationResult:
    """The outcome of one simulation.

    ``status`` is 'success' or 'failed'; ``message`` says why it stopped. ``t`` (n,) and
    ``x`` (n, 24) are the sampled states; ``outputs`` maps each output name (see
    ``footwell.numerics.rhs.OUTPUT_NAMES``, units in the names) to its time series.
    A failed run keeps its partial series up to ``failure_time_s``; ``failure_variable`` names
    the offending state variable when one went non-finite or out of bounds. ``notes`` lists
    what a reader of a successful run should know (e.g. a muscle that entered the zero-length
    floor of its force-length relation, and when).
    """

    scenario: str
    status: str
    message: str
    t: np.ndarray
    x: np.ndarray
    outputs: dict
    solver: dict
    stats: dict
    wall_s: float
    impact_time_s: float | None = None
    failure_time_s: float | None = None
    failure_variable: str | None = None
    notes: list = field(default_factory=list)
    footwell_version: str = __version__

    @property
    def success(self) -> bool:
        return self.status == "success"

    def series(self, name: str) -> np.ndarray:
        if name in self.outputs:
            return self.outputs[name]
        if name in STATE_NAMES:
            return self.x[:, STATE_NAMES.index(name)]
        from footwell.errors import suggest

        raise KeyError(f"no series {name!r}.{suggest(name, list(self.outputs) + list(STATE_NAMES))}")

    def peak(self, name: str, t_from: float | None = None, t_to: float | None = None) -> tuple[float, float]:
        """(peak value, time of peak) of a series within [t_from, t_to]."""
        s = self.series(name)
        mask = np.ones(self.t.shape, bool)
        if t_from is not None:
            mask &= self.t >= t_from - 1e-12
        if t_to is not None:
            mask &= self.t <= t_to + 1e-12
        if not mask.any():
            return float("nan"), float("nan")
        idx = np.flatnonzero(mask)
        i = idx[int(np.argmax(s[idx]))]
        return float(s[i]), float(self.t[i])

    def value_at(self, name: str, t: float) -> float:
        """A series linearly interpolated at time t."""
        return float(np.interp(t, self.t, self.series(name)))


def simulate(model, scenario: Scenario) -> SimulationResult:
    """Run one forward-dynamics simulation of ``scenario`` with ``model``."""
    from footwell.numerics import integrators as integ
    from footwell.numerics.rhs import OUTPUT_NAMES

    opts = scenario.solver
    for name in ("method", "pre_impact_method"):
        if getattr(opts, name) not in METHODS:
            raise ValueError(f"unknown solver {name} {getattr(opts, name)!r}; allowed: {', '.join(METHODS)}")
    x0 = design_state(model) if scenario.initial_state is None else np.array(scenario.initial_state, dtype=np.float64)
    if x0.shape != (NX,):
        raise ValueError(f"initial_state must have {NX} values, got shape {x0.shape}")
    inp = make_inputs(model, scenario, x0)
    A = model.arrays
    t0 = float(scenario.start_time_s)
    t1 = float(scenario.end_time_s)
    n_out = int(math.floor((t1 - t0) / opts.output_interval_s + 1e-9)) + 1
    t_out = t0 + np.arange(n_out) * opts.output_interval_s
    if t_out[-1] < t1 - 1e-12:
        t_out = np.append(t_out, t1)
    x_out = np.zeros((t_out.size, NX))
    atol = opts.atol_vector()
    wall = time.perf_counter()
    pipe = OutputPipeline(A, inp) if opts.method == "bdf" and t_out.size >= OutputPipeline.MIN_ROWS else None
    out = np.empty((t_out.size, len(OUTPUT_NAMES))) if pipe is not None else None  # filled by the pipeline
    try:
        code, n_written, t_last, bad, nfev, nacc, nrej = _integrate_phases(A, inp, opts, atol, x0, t_out, x_out, t0, t1, _impact_time(scenario),
                                                                           pipe, out)
    finally:
        if pipe is not None:
            pipe.finish()
    t_s = t_out[:n_written]
    x_s = x_out[:n_written]
    if pipe is None:
        out = outputs_in_two_threads(t_s, x_s, A, inp) if n_written else np.zeros((0, len(OUTPUT_NAMES)))
    else:
        out = out[:n_written]
    wall = time.perf_counter() - wall
    failure_var = None
    if bad >= 0:
        failure_var = STATE_NAMES[bad % NX]
    message = integ.STATUS_TEXT[code]
    if code != integ.SUCCESS:
        message += f" at t = {t_last:.6f} s"
        if failure_var:
            message += f" ({failure_var} = {_last_bad_value(x_s, bad % NX)})"
    # non-physical contact: a point deeper in a surface than the parameter file allows
    lim = model.params["contact"]["penetration_limits"]
    for col, limit in (("max_penetration_foot_m", lim["foot_m"]), ("max_penetration_seat_m", lim["seat_m"])):
        k = OUTPUT_NAMES.index(col)
        over = np.flatnonzero(out[:, k] > limit) if out.shape[0] else np.zeros(0, int)
        if over.size:
            i = int(over[0])
            code = integ.OUT_OF_BOUNDS
            t_last = float(t_s[i])
            failure_var = col
            message = f"contact penetration beyond its physical bound at t = {t_last:.6f} s ({col} = {out[i, k]:.4g} > {limit:g} m)"
            t_s, x_s, out = t_s[: i + 1], x_s[: i + 1], out[: i + 1]
            break
    notes: list[str] = []
    if inp.muscles_on and code == integ.SUCCESS and t_s.size:
        code, t_last, failure_var, message, notes, cut = _check_ce_lengths(model, t_s, x_s, code, t_last, failure_var, message)
        t_s, x_s, out = t_s[:cut], x_s[:cut], out[:cut]
    outputs = {name: out[:, i] for i, name in enumerate(OUTPUT_NAMES)}  # column views, no copies
    _add_derived_series(model, scenario, t_s, x_s, outputs)
    return SimulationResult(
        scenario=scenario.name,
        status="success" if code == integ.SUCCESS else "failed",
        message=message,
        t=t_s,
        x=x_s,
        outputs=outputs,
        solver={"method": opts.method, "pre_impact_method": opts.pre_impact_method if _impact_time(scenario) is not None else None, "rtol": opts.rtol, "atol": opts.atol, "atol_velocity": opts.atol_velocity, "atol_velocity_left_leg": opts.atol_velocity_left_leg, "max_step_s": opts.max_step_s, "output_interval_s": opts.output_interval_s},
        stats={"nfev": int(nfev), "n_accepted": int(nacc), "n_rejected": int(nrej), "code": int(code)},
        wall_s=wall,
        impact_time_s=scenario.impact_time_s if scenario.pulse is not None else None,
        failure_time_s=None if code == integ.SUCCESS else float(t_last),
        failure_variable=failure_var,
        notes=notes,
    )


def _check_ce_lengths(model, t_s, x_s, code, t_last, failure_var, message):
    """CE lengths must stay positive: a CE at or below zero length ends the run as failed at
    that sample (possible only with the zero-length floor switched off). A CE that enters the
    floor's taper (where its force is below the paper's curve) is noted with its times."""
    from footwell.numerics import integrators as integ

    taper = float(model.arrays.fl_taper)
    lce = x_s[:, 2 * NQ :]
    notes = []
    cut = t_s.size
    shortest = float(lce.min()) if lce.size else math.inf  # one pass; the searches below only when needed
    bad = np.flatnonzero((lce <= 0.0).any(axis=1)) if shortest <= 0.0 else np.zeros(0, int)
    if bad.size:
        i = int(bad[0])
        k = int(np.argmax(lce[i] <= 0.0))
        cut = i + 1
        code, t_last, failure_var = integ.OUT_OF_BOUNDS, float(t_s[i]), STATE_NAMES[2 * NQ + k]
        message = (f"{MUSCLE_NAMES[k]} CE length reached {lce[i, k]:.4g} L_CEopt at t = {t_last:.6f} s: a fibre cannot shorten to zero "
                   "length (the zero-length floor muscles.force_length.zero_length_taper_lceopt is off)")
    for k, name in enumerate(MUSCLE_NAMES):
        below = np.flatnonzero(lce[:cut, k] < taper) if taper > 0 and shortest < taper else np.zeros(0, int)
        if below.size:
            j = int(np.argmin(lce[:cut, k]))
            notes.append(f"{name} CE below the zero-length floor's taper ({taper:g} L_CEopt) from t = {t_s[below[0]]:.4f} s, "
                         f"shortest {lce[j, k]:.3f} L_CEopt at t = {t_s[j]:.4f} s; there its force is below the paper's force-length curve")
    return code, t_last, failure_var, message, notes, cut


def outputs_in_two_threads(t_s, x_s, A, inp, min_samples: int = 1000):
    """The outputs (n, NOUT) at every sample (one state-derivative evaluation each). Long series
    are split in two halves computed at the same time into the two halves of one array (the
    compiled function releases the GIL and every sample is independent, so the result is
    identical to one pass)."""
    import threading

    from footwell.numerics.rhs import NOUT, outputs_into

    n = t_s.shape[0]
    res = np.empty((n, NOUT))
    if n < min_samples:
        outputs_into(t_s, x_s, A, inp, res)
        return res
    k = n // 2
    worker = threading.Thread(target=outputs_into, args=(t_s[k:], x_s[k:], A, inp, res[k:]), daemon=True)
    worker.start()
    outputs_into(t_s[:k], x_s[:k], A, inp, res[:k])
    worker.join()
    return res


class OutputPipeline:
    """The outputs of the rows an integration has written, computed in a second thread while
    it integrates on (:func:`run_integrator` with method ``bdf`` hands them over in chunks).
    Every sample is independent and the compiled output pass releases the GIL, so the outputs
    are identical to one pass after the integration. The worker takes a hand-over at a time,
    and WORKER_ROWS rows at a time once the integration has ended; :meth:`finish` takes its
    share of what is left, in the caller's thread, and waits for the worker."""

    #: fewer rows than this: one pass after the integration (a thread costs more than it saves)
    MIN_ROWS = 1000
    #: rows computed at a time by either thread once the integration has ended: small, so that
    #: what is left is shared out finely
    WORKER_ROWS = 64

    def __init__(self, A, inp):
        import collections
        import threading

        from footwell.numerics.kernel_pointers import RepeatedCall, pointers_for
        from footwell.numerics.rhs import outputs_into_kernel

        self.A, self.inp = A, inp
        self.todo = collections.deque()
        self.cond = threading.Condition()
        self.closed = False
        self.error: BaseException | None = None
        # every hand-over's rows are slices of the same arrays, so after the first call through
        # numba's dispatch the compiled pass is called directly
        self.outputs = RepeatedCall(outputs_into_kernel, checked=(0, 1, 4))
        self.f_eval = pointers_for(A, inp)[0]
        self.worker = threading.Thread(target=self._work, daemon=True)
        self.worker.start()

    def chunk_rows(self, n_rows: int) -> int:
        """How many rows the integrator writes between two hand-overs."""
        return max(100, n_rows // 12)

    def add(self, t_rows, x_rows, res_rows) -> None:
        """Queue the outputs of states x_rows at times t_rows, to be written into res_rows."""
        if t_rows.shape[0]:
            with self.cond:
                self.todo.append((t_rows, x_rows, res_rows))
                self.cond.notify()

    def _take(self):
        """The next rows of work, or None; call with the lock held: a whole hand-over while the
        integration goes on (each call of the compiled pass costs some 20 us of glue), WORKER_ROWS
        rows once it has ended."""
        if not self.todo:
            return None
        t_rows, x_rows, res_rows = self.todo[0]
        k = self.WORKER_ROWS if self.closed else t_rows.shape[0]
        if t_rows.shape[0] > k:
            self.todo[0] = (t_rows[k:], x_rows[k:], res_rows[k:])
            return t_rows[:k], x_rows[:k], res_rows[:k]
        return self.todo.popleft()

    def _run(self, job) -> None:
        t_rows, x_rows, res_rows = job
        self.outputs(t_rows, x_rows, self.A, self.inp, res_rows, self.f_eval)

    def _work(self) -> None:
        while True:
            with self.cond:
                while not self.todo and not self.closed:
                    self.cond.wait()
                job = self._take()
            if job is None:  # closed and nothing left
                return
            try:
                self._run(job)
            except BaseException as e:  # re-raised by finish, in the caller's thread
                self.error = e

    def finish(self) -> None:
        """Compute the queued outputs that are left (here and in the worker), then stop the worker."""
        with self.cond:
            self.closed = True
            self.cond.notify()
        while True:
            with self.cond:
                job = self._take()
            if job is None:
                break
            self._run(job)
        self.worker.join()
        if self.error is not None:
            raise self.error


def _impact_time(scenario: Scenario) -> float | None:
    """The impact time when it falls strictly inside the run, else None."""
    if scenario.pulse is None:
        return None
    t = float(scenario.impact_time_s)
    return t if scenario.start_time_s < t < scenario.end_time_s else None


def integrator_arguments(A, inp, opts, atol, x0, ta, tb, t_out, x_out) -> tuple:
    """The arguments every compiled integrator starts with (see integrators.dopri5); also how
    footwell.numerics.compile_ahead learns the types the integrators will be compiled for."""
    return (float(ta), x0, float(tb), t_out, A, inp, float(opts.rtol), atol, 0.0, float(opts.max_step_s), int(opts.max_steps),
            STATE_BOUNDS, x_out)


def run_integrator(method, A, inp, opts, atol, x0, ta, tb, t_out, x_out, pipe=None, res=None, pipe_rows=None):
    """Run the compiled integrator ``method`` from (ta, x0) to tb, writing states at t_out into
    x_out; returns its (code, rows written, last time, bad index, nfev, accepted, rejected).
    With an :class:`OutputPipeline` ``pipe`` (method ``bdf`` only), the outputs of the first
    ``pipe_rows`` rows (default: all) go into the rows of ``res`` while it integrates."""
    from footwell.numerics import integrators as integ
    from footwell.numerics.kernel_pointers import RepeatedCall, pointers_for

    args = integrator_arguments(A, inp, opts, atol, x0, ta, tb, t_out, x_out)
    if pipe is not None:
        if method != "bdf":
            raise ValueError(f"outputs during the integration need method bdf, not {method!r}")
        state = integ.new_bdf_state(x0.size, float(opts.rtol), opts.newton_tol)
        counters = np.zeros(4)
        trace = np.zeros((0, 3))
        keep = t_out.size if pipe_rows is None else pipe_rows
        step = pipe.chunk_rows(t_out.size)
        written = handed = 0
        f_eval, f_jac = pointers_for(A, inp)
        resume = RepeatedCall(integ.bdf_resume_kernel)  # the same objects at every call but the row to stop at
        while True:
            r = resume(*args, counters, trace, state, min(written + step, t_out.size), f_eval, f_jac)
            written = r[1]
            n = min(written, keep)
            if n > handed:
                pipe.add(t_out[handed:n], x_out[handed:n], res[handed:n])
                handed = n
            if r[0] != integ.PAUSED:
                return r
    if method == "dopri5":
        return integ.dopri5(*args)
    if method == "bs32":
        return integ.bs32(*args, False, np.empty(x0.size), np.empty(1))
    if method == "ros34pw2":
        return integ.ros34pw2(*args, opts.jacobian_reuse, False, np.empty(x0.size), np.empty(1))
    if method == "bdf":
        return integ.bdf(*args, np.zeros(4), np.zeros((0, 3)), opts.newton_tol)
    return integ.auto_switching(*args, opts.jacobian_reuse)


def _integrate_phases(A, inp, opts, atol, x0, t_out, x_out, t0, t1, t_impact, pipe=None, res=None):
    """Integrate [t0, t1] into x_out, in two phases split at t_impact when it is not None.
    Returns the integrator's (code, rows written, last time, bad index, nfev, accepted, rejected).
    With an OutputPipeline ``pipe``, the outputs of the rows go into ``res`` as they are written."""
    from footwell.numerics import integrators as integ

    if t_impact is None:
        return run_integrator(opts.method, A, inp, opts, atol, x0, t0, t1, t_out, x_out, pipe, res)
    k = int(np.searchsorted(t_out, t_impact, side="right"))  # rows at or before the impact
    t_a = np.append(t_out[:k], t_impact)  # one extra row: the state at the impact
    x_a = np.zeros((t_a.size, x0.size))
    pipe_a = pipe if opts.pre_impact_method == "bdf" else None
    code, n_a, t_last, bad, nfev, nacc, nrej = run_integrator(opts.pre_impact_method, A, inp, opts, atol, x0, t0, t_impact, t_a, x_a,
                                                              pipe_a, None if res is None else res[:k], k)
    if pipe is not None and pipe_a is None:
        pipe.add(t_out[: min(n_a, k)], x_a[: min(n_a, k)], res[: min(n_a, k)])
    x_out[: min(n_a, k)] = x_a[: min(n_a, k)]
    if code != integ.SUCCESS:
        return code, min(n_a, k), t_last, bad, nfev, nacc, nrej
    xb0 = x_a[-1].copy()
    t_b = np.ascontiguousarray(t_out[k:])
    x_b = np.zeros((t_b.size, x0.size))
    code, n_b, t_last, bad, f2, a2, r2 = run_integrator(opts.method, A, inp, opts, atol, xb0, t_impact, t1, t_b, x_b,
                                                        pipe, None if res is None else res[k:])
    x_out[k : k + n_b] = x_b[:n_b]
    return code, k + n_b, t_last, bad, nfev + f2, nacc + a2, nrej + r2


def _last_bad_value(x_s: np.ndarray, i: int) -> str:
    return f"{x_s[-1, i]:.4g}" if x_s.shape[0] else "unknown"


def _add_derived_series(model, scenario, t, x, outputs) -> None:
    """Joint angles in degrees and the HAT centre of mass's forward travel relative to the car,
    from its position at the impact (at the start when there is no crash)."""
    for j, name in enumerate(COORDINATE_NAMES[2:], start=2):
        outputs[f"angle_{name}_deg"] = np.degrees(x[:, j]) if x.size else np.zeros(0)
    if not x.size:
        outputs["trunk_forward_m"] = np.zeros(0)
        return
    rel = outputs["hat_com_x_m"] - outputs["vehicle_x_m"]
    t_ref = scenario.impact_time_s if scenario.pulse is not None else t[0]
    outputs["trunk_forward_m"] = rel - float(np.interp(t_ref, t, rel))
