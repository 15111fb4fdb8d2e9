"""What vectorised exponentials and logarithms could buy in the foot law: `python benchmarks/foot_law_cost.py`.

The foot contact law (physics.contact_laws.foot_contact_wright1998, Hardin et al. 2004 eq. (1))
takes two logarithms and two exponentials at every loaded foot point. numba calls the C
library's scalar exp and log for them; its llvmlite is built without Intel's SVML, and LLVM 22
in llvmlite 0.50 has no ``-vector-library`` option to map them to glibc's vector library.
This prints, on this machine:

1. the loaded (foot point, surface) pairs per evaluation at every 25th output sample of the
   default MN and MX crashes (the states of benchmarks/eval_along.py): mean and largest;
2. one law evaluation's cost (fastest of 9 loops over 1,000 realistic penetrations and rates):
   - with the C library's scalar exp and log (the model's own law, as the model calls it);
   - with glibc's vector library (libmvec: ``_ZGVdN4v_log`` and ``_ZGVdN4v_exp``, four lanes,
     AVX2), called four points at a time from compiled code, when this machine has it;
   - with fdlibm's algorithms (Sun Microsystems, 1993: e_exp.c, e_log.c; within 1 ulp) written
     branch-free, so that LLVM vectorises the whole loop;
   and, for each alternative, the largest relative difference from the model's law;
3. the bound on the saving per evaluation: mean loaded pairs x (scalar - alternative).

Nothing in the model uses these alternatives (performance.md, the eleventh round). The
fdlibm versions here are for this measurement only: they flush results below 2^-1022 to zero
and assume a positive, normal argument for the logarithm.
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from footwell.experiments.braking import BrakingTargets, optimise_gradient
from footwell.experiments.crash import crash_scenarios
from footwell.experiments.reproduce import GRADIENT_START
from footwell.model.assembly import LAW_FOOT
from footwell.model.layout import NQ
from footwell.model.model import load_model
from footwell.numerics.rhs import new_workspace
from footwell.physics.contact_laws import foot_contact_wright1998
from footwell.physics.intrusion import surface_poses
from footwell.physics.skeleton_gait2d import frames_cs_into
from footwell.physics.vehicle_pulse import vehicle_motion
from footwell.simulation import make_inputs, simulate

JIT = dict(error_model="numpy")  # no division checks: the loops below vectorise


def _libmvec_available() -> bool:
    import llvmlite.binding as ll

    try:
        ll.load_library_permanently("libmvec.so.1")
    except Exception:  # not glibc on x86-64
        return False
    return bool(ll.address_of_symbol("_ZGVdN4v_log")) and "avx2" in ll.get_host_cpu_features().flatten()


def _four_lane(name):
    """A compiled call of glibc's four-lane function ``name`` on four doubles."""

    @intrinsic
    def call(typingctx, a, b, c, d):
        sig = types.UniTuple(types.float64, 4)(types.float64, types.float64, types.float64, types.float64)

        def codegen(context, builder, signature, args):
            vt = ir.VectorType(ir.DoubleType(), 4)
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vt, [vt]), name)
            v = ir.Constant(vt, ir.Undefined)
            for i, x in enumerate(args):
                v = builder.insert_element(v, x, ir.Constant(ir.IntType(32), i))
            r = builder.call(fn, [v])
            lanes = [builder.extract_element(r, ir.Constant(ir.IntType(32), i)) for i in range(4)]
            return context.make_tuple(builder, signature.return_type, lanes)

        return sig, codegen

    return call


@intrinsic
def _bits(typingctx, x):
    return types.uint64(types.float64), lambda context, builder, sig, args: builder.bitcast(args[0], ir.IntType(64))


@intrinsic
def _float(typingctx, x):
    return types.float64(types.uint64), lambda context, builder, sig, args: builder.bitcast(args[0], ir.DoubleType())


# fdlibm's constants (e_exp.c, e_log.c)
LN2_HI, LN2_LO, INV_LN2 = 6.93147180369123816490e-01, 1.90821492927058770002e-10, 1.44269504088896338700e00
P1, P2, P3 = 1.66666666666666019037e-01, -2.77777777770155933842e-03, 6.61375632143793436117e-05
P4, P5 = -1.65339022054652515390e-06, 4.13813679705723846039e-08
LG1, LG2, LG3, LG4 = 6.666666666666735130e-01, 3.999999999940941908e-01, 2.857142874366239149e-01, 2.222219843214978396e-01
LG5, LG6, LG7 = 1.818357216161805012e-01, 1.531383769920937332e-01, 1.479819860511658591e-01
ROUND = 6755399441055744.0  # 1.5 * 2^52: x + ROUND rounds x to an integer held in the low bits
EXP_BIAS = 4503599627371519.0  # 2^52 + 1023


@numba.njit(inline="always", **JIT)
def exp_fdlibm(x):
    """exp(x) by fdlibm's reduction x = k ln2 + r and its rational approximation; 0 below -708."""
    kd = x * INV_LN2 + ROUND
    k = _bits(kd) - _bits(ROUND)
    kf = kd - ROUND
    hi = x - kf * LN2_HI
    lo = kf * LN2_LO
    r = hi - lo
    t = r * r
    c = r - t * (P1 + t * (P2 + t * (P3 + t * (P4 + t * P5))))
    y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi)
    e = _float(_bits(y) + (k << np.uint64(52)))
    return e if x > -708.0 else 0.0


@numba.njit(inline="always", **JIT)
def log_fdlibm(x):
    """log(x), x > 0 and normal, by fdlibm's x = 2^k (1 + f), sqrt(2)/2 <= 1 + f < sqrt(2)."""
    b = _bits(x)
    m = b & np.uint64(0x000FFFFFFFFFFFFF)
    i = (m + np.uint64(0x95F6400000000)) & np.uint64(0x0010000000000000)
    f = _float(m | (i ^ np.uint64(0x3FF0000000000000))) - 1.0
    k = _float(((b >> np.uint64(52)) + (i >> np.uint64(52))) | np.uint64(0x4330000000000000)) - EXP_BIAS
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    r = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7))) + w * (LG2 + w * (LG4 + w * LG6))
    hfsq = 0.5 * f * f
    return k * LN2_HI - ((hfsq - (s * (hfsq + r) + k * LN2_LO)) - f)


@numba.njit(**JIT)
def _law_libm(reps, p, pd, law, out):
    for _ in range(reps):
        for i in range(p.shape[0]):
            out[i] = foot_contact_wright1998(p[i], pd[i], law[0], law[1], law[2], law[3], law[4], law[5])


@numba.njit(**JIT)
def _law_fdlibm(reps, p, pd, law, out):
    a, b, c, d, e, v = law[0], law[1], law[2], law[3], law[4], law[5]
    for _ in range(reps):
        for i in range(p.shape[0]):
            lp = log_fdlibm(p[i])
            f = a * exp_fdlibm(b * lp) + c * pd[i] * exp_fdlibm(d * lp + 0.5 * (e - 1.0) * log_fdlibm(pd[i] * pd[i] + v * v))
            out[i] = f if f > 0.0 else 0.0


def _law_libmvec():
    log4, exp4 = _four_lane("_ZGVdN4v_log"), _four_lane("_ZGVdN4v_exp")

    @numba.njit(**JIT)
    def loop(reps, p, pd, law, out):
        a, b, c, d, e, v = law[0], law[1], law[2], law[3], law[4], law[5]
        h = 0.5 * (e - 1.0)
        vv = v * v
        for _ in range(reps):
            for i in range(0, p.shape[0], 4):  # 1,000 points: whole quadruples
                q0, q1, q2, q3 = pd[i], pd[i + 1], pd[i + 2], pd[i + 3]
                l0, l1, l2, l3 = log4(p[i], p[i + 1], p[i + 2], p[i + 3])
                m0, m1, m2, m3 = log4(q0 * q0 + vv, q1 * q1 + vv, q2 * q2 + vv, q3 * q3 + vv)
                e0, e1, e2, e3 = exp4(b * l0, b * l1, b * l2, b * l3)
                g0, g1, g2, g3 = exp4(d * l0 + h * m0, d * l1 + h * m1, d * l2 + h * m2, d * l3 + h * m3)
                f0, f1, f2, f3 = a * e0 + c * q0 * g0, a * e1 + c * q1 * g1, a * e2 + c * q2 * g2, a * e3 + c * q3 * g3
                out[i] = f0 if f0 > 0.0 else 0.0
                out[i + 1] = f1 if f1 > 0.0 else 0.0
                out[i + 2] = f2 if f2 > 0.0 else 0.0
                out[i + 3] = f3 if f3 > 0.0 else 0.0

    return loop


@numba.njit
def _loaded_pairs(t, x, A, inp):
    """The (foot point, surface) pairs behind a surface's line within its length at (t, x):
    the points at which the model evaluates the foot law."""
    ws = new_workspace()
    frames_cs_into(x[0:NQ], x[NQ : 2 * NQ], A.joint_offset, ws.theta, ws.omega, ws.origin, ws.ovel, ws.cs, ws.sn)
    vd, vv, _ = vehicle_motion(t, inp.pulse_t0, inp.pulse_dt, inp.pulse_a, inp.pulse_v, inp.pulse_d)
    surface_poses(t, A, inp, vd, vv, ws.pose)
    pose = ws.pose
    n = 0
    for i in range(A.cp_seg.shape[0]):
        if A.cp_law[i] != LAW_FOOT:
            continue
        s = A.cp_seg[i]
        px = ws.origin[s, 0] + ws.cs[s] * A.cp_xy[i, 0] - ws.sn[s] * A.cp_xy[i, 1]
        py = ws.origin[s, 1] + ws.sn[s] * A.cp_xy[i, 0] + ws.cs[s] * A.cp_xy[i, 1]
        for j in range(A.cp_surf_lo[i], A.cp_surf_hi[i]):
            rx = px - pose[j, 0]
            ry = py - pose[j, 1]
            along = rx * pose[j, 2] + ry * pose[j, 3]
            if 0.0 <= along <= A.surf_frame[j, 2] and rx * -pose[j, 3] + ry * pose[j, 2] < 0.0:
                n += 1
    return n


def _fastest_ns(loop, p, pd, law, out, reps=200, rounds=9):
    loop(1, p, pd, law, out)
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        loop(reps, p, pd, law, out)
        best = min(best, time.perf_counter() - t0)
    return 1e9 * best / (reps * p.size)


def main() -> int:
    model = load_model()
    A = model.arrays
    opt = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    scenarios = crash_scenarios(model, opt.evaluation.end_state, opt.activations)
    mean_loaded = {}
    for name in ("MN", "MX"):
        sc = scenarios[name]
        r = simulate(model, sc)
        inp = make_inputs(model, sc, sc.initial_state)
        counts = np.array([_loaded_pairs(float(r.t[k]), np.ascontiguousarray(r.x[k]), A, inp) for k in range(0, r.t.size, 25)])
        mean_loaded[name] = counts.mean()
        print(f"{name}: loaded foot (point, surface) pairs per evaluation over {counts.size} states: "
              f"mean {counts.mean():.1f}, largest {counts.max()}")
    rng = np.random.default_rng(2024)
    p = rng.uniform(1e-5, 2e-2, 1000)  # m: up to the crash's deepest foot penetrations
    pd = rng.normal(0.0, 0.5, 1000)  # m/s
    law = np.ascontiguousarray(A.foot_law)
    ref = np.empty(1000)
    scalar = _fastest_ns(_law_libm, p, pd, law, ref)
    print(f"foot law, C library's scalar exp and log (the model): {scalar:.1f} ns per point")
    loops = [("fdlibm, branch-free and vectorised by LLVM", _law_fdlibm)]
    if _libmvec_available():
        loops.insert(0, ("glibc libmvec, four lanes a call", _law_libmvec()))
    else:
        print("glibc's libmvec with AVX2: not on this machine")
    for label, loop in loops:
        out = np.empty(1000)
        ns = _fastest_ns(loop, p, pd, law, out)
        loaded = out > 0.0
        rel = np.max(np.abs(out[loaded] - ref[loaded]) / ref[loaded])
        saving = ", ".join(f"{k} {1e-3 * v * (scalar - ns):.2f} us" for k, v in mean_loaded.items())
        print(f"foot law, {label}: {ns:.1f} ns per point (largest relative difference {rel:.1e}); "
              f"at most saved per evaluation: {saving}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
