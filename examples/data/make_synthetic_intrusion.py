"""Write the synthetic toepan-intrusion test files used by the intrusion example and tests
(deterministic). Not measured data: every file says SYNTHETIC in its header.

One made-up history in three formats: the toepan moves 130 mm rearward (towards the occupant),
a C2 smoothstep from 25 ms after the impact over 55 ms, sampled at 10 kHz from 20 ms before the
impact to 200 ms after it, with a 0.5 mm sensor offset and 0.3 mm of seeded white noise.

* ``v09002.EV5`` (NHTSA EV5 ASCII): curve 210, SENTYP DS (displacement), SENATT TOEP, AXIS XG,
  YUNITS MM, SAE J211 sign (+x forward, so the rearward intrusion is negative), and curve 94, a
  48 km/h 90 ms haversine x accelerometer on the rear seat crossmember (as v09001), so that the
  reader has to tell the displacement curve from the accelerometer;
* ``isomme_intrusion/SYN002.mme`` (ISO-MME): channel ``10TOPA000000DSX0`` (a displacement, DS,
  along X, unfiltered), in mm, SAE sign;
* ``toepan_intrusion.csv``: columns time_ms and toepan_intrusion_mm, intrusion positive rearward.

    python examples/data/make_synthetic_intrusion.py
"""

from pathlib import Path

import numpy as np

from footwell.io.output import write_text
from footwell.io.synthetic import padded_signal, write_ev5_curves, write_isomme
from footwell.physics.intrusion import smoothstep
from footwell.physics.vehicle_pulse import KMH, analytic_pulse

dt = 1e-4
t = np.round(np.arange(-200, 2001) * dt, 10)
rear_mm, _ = smoothstep("smoothstep_c2", t, 0.025, 0.055, 130.0)
rng = np.random.default_rng(9002)
measured_x_mm = -rear_mm + 0.5 + 0.3 * rng.standard_normal(t.size)  # SAE x: rearward is negative

pulse = analytic_pulse("haversine", 0.09, delta_v_m_per_s=48 * KMH, dt_s=dt)
tp, a = padded_signal(pulse, pre_s=0.02, post_s=t[-1] - 0.09 + 1e-9, bias_g=0.3, noise_g=0.2, seed=9001)
a = a[: t.size]

here = Path(__file__).parent
for old in here.glob("v09002.*"):
    old.unlink()
write_ev5_curves(here, 9002, t, {
    94: ("AC", "FLRR", "XG", "G'S", "RIGHT REAR SEAT CROSSMEMBER X", a),
    210: ("DS", "TOEP", "XG", "MM", "TOEPAN RIGHT X DISPLACEMENT (SYNTHETIC)", measured_x_mm),
})
write_isomme(here / "isomme_intrusion", "SYN002", t, measured_x_mm, code="10TOPA000000DSX0", unit="mm", what="toepan displacement x")
write_text(here / "toepan_intrusion.csv", "time_ms,toepan_intrusion_mm\n"
           + "\n".join(f"{ti * 1000:.3f},{-xi:.4f}" for ti, xi in zip(t, measured_x_mm)) + "\n")
