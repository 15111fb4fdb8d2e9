"""Passive elastic joint moments of hip, knee and ankle after Riener & Edrich 1999.

Source: Riener R, Edrich T (1999) Identification of passive elastic joint moments in the lower
extremities. J. Biomech. 32:539-544, as used by Hardin et al. 2004 in place of the muscles'
parallel elastic elements (model-notes section 3).

Riener & Edrich's convention: angles in degrees, hip flexion +, knee flexion +, ankle
plantarflexion +; moments in N m, positive = hip flexion, knee flexion, ankle plantarflexion.
Each moment is ``M = constant + sum_i sign_i exp(c0_i + cH_i phiH + cK_i phiK + cA_i phiA)``.

Model convention (gait2d): all angles counter-clockwise positive with the person facing +x:
hip flexion +, knee flexion - (knee angle negative when bent), ankle dorsiflexion +. Hence
phiH = +q_hip, phiK = -q_knee, phiA = -q_ankle (degrees) and the generalised joint torques are
tau_hip = +M_H, tau_knee = -M_K, tau_ankle = -M_A (N m, counter-clockwise on the distal segment).
"""

from __future__ import annotations

import math

import numpy as np

from footwell.numerics.compile import njit_inline

RAD2DEG = 180.0 / math.pi


@njit_inline
def riener_edrich_moments(q_hip, q_knee, q_ankle, terms, constants):
    """Passive joint torques (tau_hip, tau_knee, tau_ankle) in N m, model convention.

    ``terms``: (n, 6) array, rows [moment index 0=hip 1=knee 2=ankle, sign, c0, per_deg_hip,
    per_deg_knee, per_deg_ankle]; ``constants``: (3,) constant term of each moment (N m).
    Angles q_* in radians, model convention (see module docstring).
    """
    ph = q_hip * RAD2DEG
    pk = -q_knee * RAD2DEG
    pa = -q_ankle * RAD2DEG
    m0 = constants[0]
    m1 = constants[1]
    m2 = constants[2]
    for i in range(terms.shape[0]):
        val = terms[i, 1] * math.exp(terms[i, 2] + terms[i, 3] * ph + terms[i, 4] * pk + terms[i, 5] * pa)
        k = int(terms[i, 0])
        if k == 0:
            m0 += val
        elif k == 1:
            m1 += val
        else:
            m2 += val
    return m0, -m1, -m2


def pack_terms(params: dict) -> tuple[np.ndarray, np.ndarray]:
    """Turn the passive-moment parameter tables into the (terms, constants) arrays used above."""
    rows = []
    consts = np.zeros(3)
    for k, joint in enumerate(("hip", "knee", "ankle")):
        consts[k] = params[joint]["constant_Nm"]
        for t in params[joint]["terms"]:
            rows.append([k, t["sign"], t["c0"], t["per_deg_hip"], t["per_deg_knee"], t["per_deg_ankle"]])
    return np.array(rows, dtype=np.float64), consts
