"""Layout of the state vector (no numerical dependencies, cheap to import)."""

from __future__ import annotations

from footwell.model.schema import MUSCLE_NAMES

COORDINATE_NAMES = ("hat_x", "hat_y", "hat_angle", "hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l")
NQ = len(COORDINATE_NAMES)
NMUS = len(MUSCLE_NAMES)
#: state: q (9), qd (9), L_CE/L_CEopt of the six muscles
NX = 2 * NQ + NMUS
STATE_NAMES = (
    tuple(f"q_{n}" for n in COORDINATE_NAMES) + tuple(f"qd_{n}" for n in COORDINATE_NAMES) + tuple(f"lce_{n}" for n in MUSCLE_NAMES)
)
