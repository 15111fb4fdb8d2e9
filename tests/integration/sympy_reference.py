"""An independent derivation of the skeleton's equations of motion with sympy.physics.mechanics
(Kane's method), used only by the tests. It shares nothing with footwell's own derivation
except the numerical body parameters.

Loads: gravity at every centre of mass, a torque at each of the six joints (acting on the
child, reaction on the parent), and a point force on each foot and on the HAT.
"""

from __future__ import annotations

import functools

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me


@functools.lru_cache(maxsize=1)
def build():
    q = me.dynamicsymbols("q0:9")
    u = me.dynamicsymbols("u0:9")
    mass = sm.symbols("m0:7")
    inertia = sm.symbols("I0:7")
    cx = sm.symbols("cx0:7")
    cy = sm.symbols("cy0:7")
    lt, ls, g = sm.symbols("lt ls g")
    tau = sm.symbols("tau3:9")
    fpt = sm.symbols("fx0:3 fy0:3 px0:3 py0:3")
    fx, fy, px, py = fpt[0:3], fpt[3:6], fpt[6:9], fpt[9:12]

    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    A = N.orientnew("A", "Axis", (q[2], N.z))
    B = A.orientnew("B", "Axis", (q[3], A.z))
    C = B.orientnew("C", "Axis", (q[4], B.z))
    D = C.orientnew("D", "Axis", (q[5], C.z))
    E = A.orientnew("E", "Axis", (q[6], A.z))
    F = E.orientnew("F", "Axis", (q[7], E.z))
    G = F.orientnew("G", "Axis", (q[8], F.z))
    frames = [A, B, C, D, E, F, G]
    A.set_ang_vel(N, u[2] * N.z)
    B.set_ang_vel(A, u[3] * A.z)
    C.set_ang_vel(B, u[4] * B.z)
    D.set_ang_vel(C, u[5] * C.z)
    E.set_ang_vel(A, u[6] * A.z)
    F.set_ang_vel(E, u[7] * E.z)
    G.set_ang_vel(F, u[8] * F.z)

    hip = O.locatenew("hip", q[0] * N.x + q[1] * N.y)
    hip.set_vel(N, u[0] * N.x + u[1] * N.y)
    knee_r = hip.locatenew("knee_r", -lt * B.y)
    ankle_r = knee_r.locatenew("ankle_r", -ls * C.y)
    knee_l = hip.locatenew("knee_l", -lt * E.y)
    ankle_l = knee_l.locatenew("ankle_l", -ls * F.y)
    origins = [hip, hip, knee_r, ankle_r, hip, knee_l, ankle_l]
    knee_r.v2pt_theory(hip, N, B)
    ankle_r.v2pt_theory(knee_r, N, C)
    knee_l.v2pt_theory(hip, N, E)
    ankle_l.v2pt_theory(knee_l, N, F)

    bodies = []
    loads = []
    for s in range(7):
        fr = frames[s]
        cm = origins[s].locatenew(f"cm{s}", cx[s] * fr.x + cy[s] * fr.y)
        cm.v2pt_theory(origins[s], N, fr)
        body = me.RigidBody(f"b{s}", cm, fr, mass[s], (me.inertia(fr, 0, 0, inertia[s]), cm))
        bodies.append(body)
        loads.append((cm, -mass[s] * g * N.y))
    parent = [None, A, B, C, A, E, F]
    for k, s in enumerate(range(1, 7)):
        loads.append((frames[s], tau[k] * N.z))
        loads.append((parent[s], -tau[k] * N.z))
    for k, s in enumerate((3, 6, 0)):
        P = origins[s].locatenew(f"load{s}", px[k] * frames[s].x + py[k] * frames[s].y)
        P.v2pt_theory(origins[s], N, frames[s])
        loads.append((P, fx[k] * N.x + fy[k] * N.y))

    kd = [qi.diff() - ui for qi, ui in zip(q, u)]
    km = me.KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=kd)
    km.kanes_equations(bodies, loads)
    syms = list(q) + list(u) + list(mass) + list(inertia) + list(cx) + list(cy) + [lt, ls, g] + list(tau) + list(fpt)
    Mf = sm.lambdify(syms, km.mass_matrix, "numpy", cse=True)
    ff = sm.lambdify(syms, km.forcing, "numpy", cse=True)
    return Mf, ff


def accelerations(q, qd, arrays, gravity, joint_torques, forces, points):
    """qdd from the sympy model. ``forces`` (3, 2) and ``points`` (3, 2, local coordinates) are the
    point loads on the right foot, the left foot and the HAT."""
    Mf, ff = build()
    a = arrays
    args = (
        list(q)
        + list(qd)
        + list(a.seg_mass)
        + list(a.seg_inertia)
        + list(a.seg_com[:, 0])
        + list(a.seg_com[:, 1])
        + [-a.joint_offset[2, 1], -a.joint_offset[3, 1], gravity]
        + list(joint_torques)
        + list(forces[:, 0])
        + list(forces[:, 1])
        + list(points[:, 0])
        + list(points[:, 1])
    )
    M = np.array(Mf(*args), dtype=float)
    f = np.array(ff(*args), dtype=float).reshape(-1)
    return np.linalg.solve(M, f), M
