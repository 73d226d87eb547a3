"""Generate tests/data/calibration/: an as-built platform's measurements, from OpenSees.

The "real machine" is ``calibration.as_built(hou-6pss, seed 13)`` (joints ±20 µm, rails
±0.5 mrad, flexure diameters ±0.4 %).  At poses drawn uniformly in ±5 mm / ±2.5° (kept when
the nominal inputs stay 0.5 mm inside the stroke) the platform is commanded with the nominal
model's equilibrium IK; the OpenSees large-deflection forward analysis of the as-built
platform (mesh refined 2×: ≤ 0.05 µm discretisation error, docs/fea.md) gives the poses it
really reaches.  Written:

* ``as_built.toml`` — the true platform (for checks only; a calibration never reads it);
* ``measurements.csv`` — 60 rows, s1..s6 and the reached pose plus Gaussian noise
  (0.05 µm, 1 µrad);
* ``holdout.csv`` — 20 other rows, s1..s6 and the reached pose without noise.

Run: ``.venv/bin/python scripts/make_calibration_data.py`` (two OpenSees workers; ≈ 4 min on an idle machine).
"""

from pathlib import Path

import numpy as np

import elastokin as ek
from elastokin.calibration import Measurements, as_built

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "calibration"
SEED = 13
N_FIT, N_HOLDOUT = 60, 20
TRANSLATION, ROTATION = 5.0, 2.5  # mm, deg
NOISE_TRANSLATION, NOISE_ROTATION = 0.05e-3, np.degrees(1e-6)  # mm, deg
MARGIN = 0.5  # mm inside the stroke


def main():
    nominal = ek.load_platform("hou-6pss")
    truth = as_built(nominal, SEED)
    rng = np.random.default_rng(SEED)
    model = ek.NonlinearModel(nominal)
    poses, inputs = [], []
    while len(poses) < N_FIT + N_HOLDOUT:
        q = np.r_[rng.uniform(-TRANSLATION, TRANSLATION, 3), rng.uniform(-ROTATION, ROTATION, 3)]
        s = model.inverse(q, check_limits=False)
        if np.all(np.abs(s) <= np.abs(nominal.strokes).min() - MARGIN):
            poses.append(q)
            inputs.append(s)
    s = np.array(inputs)
    fea = ek.fea.forward(
        truth, s, solver="opensees", mesh=ek.fea.MeshSpec().refined(2), stresses=False, workers=2, timeout=7200.0
    )
    reached = np.array(fea.poses)
    noise = rng.normal(size=(N_FIT, 6)) * np.r_[[NOISE_TRANSLATION] * 3, [NOISE_ROTATION] * 3]
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "as_built.toml").write_text(truth.to_toml())
    Measurements(s[:N_FIT], reached[:N_FIT] + noise).to_csv(OUT / "measurements.csv")
    Measurements(s[N_FIT:], reached[N_FIT:]).to_csv(OUT / "holdout.csv")
    miss = np.abs(reached - poses)
    print(
        f"written to {OUT}: nominal model misses the reached poses by up to "
        f"{1e3 * miss[:, :3].max():.1f} µm and {1e3 * np.radians(miss[:, 3:].max()):.3f} mrad"
    )


if __name__ == "__main__":
    main()
