"""The built-in joint layout is what scripts/fit_hou_geometry.py derives from Table II."""

import importlib.util
from pathlib import Path

import numpy as np

import elastokin as ek

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "fit_hou_geometry.py"


def test_rerunning_the_fit_reproduces_the_builtin_layout():
    spec = importlib.util.spec_from_file_location("fit_hou_geometry", SCRIPT)
    fit = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fit)
    builtin = ek.load_platform("hou-6pss")
    z = fit.fit(builtin)
    fitted = fit.platform_for(builtin, z[:-1])
    # the file stores 7 decimals (0.1 nm); SLSQP's end point is reproducible to ≈ 1 nm
    np.testing.assert_allclose(fitted.base_joints, builtin.base_joints, atol=1e-5)
    np.testing.assert_allclose(fitted.platform_joints, builtin.platform_joints, atol=1e-5)
    np.testing.assert_allclose(fitted.home, builtin.home, atol=1e-5)
    r = fit.residuals(z, builtin)
    assert np.abs(r[:30]).max() <= fit.TOL_EK and np.abs(r[30:]).max() <= fit.TOL_FEA
