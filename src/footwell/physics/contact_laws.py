"""Contact force laws between body points and the car's interior surfaces, and friction.

All laws take the penetration p (m, positive when the point is inside the surface) and its
rate pdot (m/s, positive while penetrating deeper), both measured relative to the moving
vehicle surface, and return the normal force on the body (N, >= 0: a contact never pulls).
"""

from __future__ import annotations

import math

from footwell.numerics.compile import njit_inline


@njit_inline
def foot_contact_wright1998(p, pdot, a, b, c, d, e, v_reg):
    """Foot-toepan / foot-floorpan contact, Hardin et al. 2004 eq. (1) (law of Wright et al. 1998).

    F = a p^b + c p^d sign(pdot) |pdot|^e, with the paper's constants a = 8839, b = 1.066,
    c = 376.8, d = 0.4456, e = 0.3896 (F in N, p in m, pdot in m/s), fitted to a heel impact with
    a soft shoe (Aerts & De Clercq 1993). sign(pdot)|pdot|^e is continued smoothly below
    |pdot| = v_reg as pdot (pdot^2 + v_reg^2)^((e-1)/2), which equals it to within 1 % for
    |pdot| > 7 v_reg; the damping term is negative while unloading and the total is clamped
    at F >= 0. Zero when p <= 0.
    """
    if p <= 0.0:
        return 0.0
    # p^b and p^d share one logarithm, and p^d (pdot^2 + v^2)^((e-1)/2) is one exponential:
    # two logarithms and two exponentials at every loaded point
    lp = math.log(p)
    elastic = a * math.exp(b * lp)
    damping = c * pdot * math.exp(d * lp + 0.5 * (e - 1.0) * math.log(pdot * pdot + v_reg * v_reg))
    f = elastic + damping
    return f if f > 0.0 else 0.0


@njit_inline
def linear_spring_damper(p, pdot, k, c):
    """Seat pan and seat back points (Hardin et al. 2004): F = k p + c pdot for p > 0, clamped at F >= 0.

    k in N/m, c in N s/m per point; the paper's values give 2 cm of seat deformation under full
    body weight and critical damping.
    """
    if p <= 0.0:
        return 0.0
    f = k * p + c * pdot
    return f if f > 0.0 else 0.0


@njit_inline
def knee_bolster_hunt_crossley(p, pdot, k, lam):
    """Knee-instrument-panel (knee bolster) contact, one per knee: a linear spring with
    Hunt & Crossley's (1975) damping, which grows with the penetration:

        F = k p + lam p pdot = k p (1 + alpha pdot),   lam = alpha k,   clamped at F >= 0,

    p (m) the penetration of the knee (a circle of the knee radius about the knee joint centre)
    into the bolster face, pdot (m/s) its rate, both relative to the moving car; k in N/m, lam in
    N s/m^2, alpha in s/m; F (N) on the knee along the face's normal. Unlike a linear dashpot
    (k p + c pdot, the paper's seat law), the damping force is zero at first touch, so the force
    rises continuously from zero as a padded bolster's does. For small losses Hunt & Crossley's
    coefficient of restitution at impact speed v is e = 1 - (2/3) alpha v. Values and sources:
    model/data/knee_bolster_rupp2008.toml (k = 100 kN/m, alpha = 0.5 s/m). Zero when p <= 0.
    """
    if p <= 0.0:
        return 0.0
    f = k * p + lam * p * pdot
    return f if f > 0.0 else 0.0


@njit_inline
def smooth_coulomb_friction(normal_force, slip_velocity, mu, v0):
    """Tangential friction force (N), opposing the slip velocity relative to the surface.

    F_t = -mu F_n v / sqrt(v^2 + v0^2): a smooth approximation of Coulomb friction (Cole et al.
    1996; form of gait2d eq. 14) that tends to -mu F_n sign(v) for |v| >> v0 and is linear in v
    (a viscous creep) for |v| << v0.
    """
    return -mu * normal_force * slip_velocity / math.sqrt(slip_velocity * slip_velocity + v0 * v0)


@njit_inline
def belt_tension(length, rest_length, stiffness):
    """Tension (N) of a tension-only linear belt spring: k (L - L0) when stretched, else 0.

    Hardin et al. 2004: lap belt 15 % elongation at 11,120 N, shoulder belt 100 % at 11,120 N,
    i.e. k = 11,120 N / (elongation * L0).
    """
    stretch = length - rest_length
    return stiffness * stretch if stretch > 0.0 else 0.0


@njit_inline
def belt_force(stretch, stretch_rate, stiffness, damping, force_limit, damped, limited):
    """Tension (N) of a belt with the restraint options of docs/model.md section 9.4 (issue 13).

    Tension-only: 0 while the belt is slack (stretch s = L - L0(t) <= 0, m). While stretched,
    F = k s (the paper's spring; k in N/m) plus, when ``damped``, the webbing's damping
    c sdot (c in N s/m, sdot = dL/dt - dL0/dt the stretch rate in m/s, > 0 while stretching),
    the sum clamped at F >= 0 (a belt never pushes; while it unloads faster than the spring
    relaxes it goes limp); then, when ``limited``, capped at the load limiter's plateau F_lim (N):
    F = min(max(k s + c sdot, 0), F_lim). The cap is elastic: unloading follows the same line.
    With neither option this is :func:`belt_tension`. The stretch and rate are relative to
    the belt's current rest length (see :func:`pretensioner_pull_in`).

    Sources (restraints_footwell.toml): the damping is an assumption (no published webbing
    coefficient was found; c = 2 zeta sqrt(k m_HAT), zeta = 0.10 by default, sized like the
    paper's contact damping); the plateau is Foret-Bruno et al. 2001's 4 kN shoulder-belt
    limiter. Sign: F >= 0 is the tension, pulling the body towards the anchor.
    """
    if stretch <= 0.0:
        return 0.0
    f = stiffness * stretch
    if damped:
        f += damping * stretch_rate
        if f < 0.0:
            f = 0.0
    if limited and f > force_limit:
        f = force_limit
    return f


@njit_inline
def pretensioner_pull_in(t, t_fire, duration, pull_in):
    """Webbing pulled in by a pretensioner at time t (s): (shortening of the rest length in m,
    its rate in m/s).

    Zero before the firing time t_fire (s, simulation time), then a smoothstep over
    ``duration`` (s), pull_in (3 u^2 - 2 u^3) with u = (t - t_fire) / duration, and the full
    pull_in (m) after: the retractor locks and the belt stays shortened. Continuous with a
    continuous rate (C1); the rate is 6 pull_in u (1 - u) / duration, largest (1.5 times the
    mean) at mid-stroke. The belt's rest length is L0(t) = L0 - shortening.

    Source: retractor pretensioners pull in roughly 5-15 cm within about 10-20 ms of firing
    (crash-data section 7); the smoothstep shape is footwell's choice (C1, no extra state).
    Defaults (restraints_footwell.toml): 0.05 m on the shoulder belt, fired 12 ms after the
    impact, over 10 ms.
    """
    u = (t - t_fire) / duration
    if u <= 0.0:
        return 0.0, 0.0
    if u >= 1.0:
        return pull_in, 0.0
    return pull_in * u * u * (3.0 - 2.0 * u), 6.0 * pull_in * u * (1.0 - u) / duration
