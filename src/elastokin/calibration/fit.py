"""``calibrate``: identify the as-built platform from measured poses.

The fit minimises the measured components' misfit, each in units of its measurement σ,

    r_k(θ) = (h_j(f(s_k; θ)) − q_kj) / σ_j      (every measured component j of row k),

where ``f`` is the forward model of the platform with parameters θ
(:class:`~elastokin.calibration.parameters.Parametrisation`), ``h`` the instrument's reading
of a pose (identity unless ``fit_frame``) and ``q`` the measurement.

Identifiability first: the Jacobian ``J = ∂r/∂z`` in scaled parameters ``θ = θ₀ + diag(scale) z``
is computed by forward differences of the model over all poses at once, one perturbed platform
per parameter.  Its SVD ``J = U Σ Vᵀ`` splits parameter space: a direction whose singular
value is below ``min_singular_value`` (1: the data see a deviation of one prior scale no better
than one measurement σ) is *unidentifiable*, reported by name and held at nominal; the fit
moves only in the span of the others, ``z = V_id c`` — the truncated-SVD (minimum-norm)
solution.  ``scipy.optimize.least_squares`` (trust-region reflective) solves for ``c``, with an
optional robust loss.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import qr
from scipy.optimize import least_squares

from .._model_options import model_factory
from ..errors import ConfigError
from ..platform import Platform
from .measurements import Measurements
from .parameters import Parametrisation, instrument_reading
from .result import CalibrationResult, ParameterEstimate, Residuals

LOSSES = ("linear", "soft_l1", "huber")
#: Residual (in σ) where a robust loss turns from quadratic to linear.
ROBUST_SCALE = 3.0
#: Forward-difference step, in units of each parameter's prior scale.
FD_STEP = 1e-3
#: Singular values below this fraction of the largest are numerically zero.
RCOND = 1e-9
#: … and below this one "no effect on the data": exact invariances show up at ≈ 2e-8 (the
#: forward differences' second-order error at ``FD_STEP``), the weakest real one at ≈ 5e-4 (hou-6pss).
ZERO = 1e-6


def calibrate(
    platform: Platform,
    measurements: Measurements,
    *,
    model: str = "nonlinear",
    model_options=None,
    parameters: str = "geometry",
    fit_frame: bool = False,
    sigma_translation: float = 1e-4,
    sigma_rotation: float = 1e-4,
    loss: str = "linear",
    min_singular_value: float = 1.0,
    max_iterations: int = 30,
) -> CalibrationResult:
    """Fit the as-built geometry (and flexure diameters) of a platform to measured poses.

    Parameters
    ----------
    platform : Platform
        The nominal platform (the drawing).
    measurements : Measurements
        Commanded inputs and measured poses (any subset of components per row).
    model : {"nonlinear", "linear", "rigid"}
        The kinematic model whose forward solve predicts the poses.
    model_options : mapping, optional
        Keyword arguments of the model's constructor, e.g. ``{"shear": True}``: shear-deformable
        legs (``NonlinearModel(shear=True)``); every forward solve of the fit, and the residuals
        before and after, use them.  An option the model does not take is a ConfigError naming
        those it does.
    parameters : {"geometry", "geometry+stiffness"}
        Per leg: base joint (3), rail direction (2), platform joint (3), leg length (1);
        ``"geometry+stiffness"`` adds the lower and upper flexure diameter.
    fit_frame : bool
        Also fit the instrument's rigid offset (6: axes rotation and tracked point's offset
        from P).
    sigma_translation : float
        Measurement σ of x, y, z, mm (default 0.1 µm).
    sigma_rotation : float
        Measurement σ of rx, ry, rz, degrees (default 1e-4° ≈ 1.7 µrad).
    loss : {"linear", "soft_l1", "huber"}
        ``"linear"``: plain least squares; the robust losses turn linear beyond
        ``ROBUST_SCALE`` = 3 σ, so an outlier pulls with a bounded force.
    min_singular_value : float
        Identifiability threshold on the scaled Jacobian's singular values (see the module
        docstring).
    max_iterations : int
        Jacobian evaluations (Gauss–Newton steps) at most.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    ConfigError
        Malformed arguments, actuators beyond the stroke, or fewer measured components than
        the parameters need (the message says how many more).
    ConvergenceError
        The model's forward solve failed at some measured input.
    """
    if not isinstance(platform, Platform):
        raise ConfigError(f"expected a Platform (see elastokin.load_platform), got {type(platform).__name__}")
    if not isinstance(measurements, Measurements):
        raise ConfigError(f"expected Measurements (see elastokin.read_measurements), got {type(measurements).__name__}")
    make_model = model_factory(model, model_options, platform)
    if loss not in LOSSES:
        raise ConfigError(f"loss must be one of {', '.join(LOSSES)}, got {loss!r}")
    for name, value in (
        ("sigma_translation", sigma_translation),
        ("sigma_rotation", sigma_rotation),
        ("min_singular_value", min_singular_value),
    ):
        if not (isinstance(value, (int, float)) and value > 0 and np.isfinite(value)):
            raise ConfigError(f"{name} must be a positive number, got {value!r}")
    measurements.check_stroke(platform)
    par = Parametrisation.of(platform, parameters, fit_frame)
    needed = par.size - par.structural_nullity()
    if measurements.count < needed:
        missing = needed - measurements.count
        raise ConfigError(
            f"{measurements.source}: {measurements.count} measured components cannot identify the {needed} "
            f"independent {parameters} parameters{' and frame' if fit_frame else ''}; measure at least {missing} "
            f"more components (e.g. {-(-missing // 6)} more full poses)"
        )

    problem = _Problem(par, measurements, make_model, np.r_[[sigma_translation] * 3, [sigma_rotation] * 3])
    r0 = problem.residual(par.nominal)
    J0 = problem.jacobian(par.nominal, r0)
    _, sv0, Vt = np.linalg.svd(J0, full_matrices=False)
    keep = sv0 >= max(min_singular_value, RCOND * sv0[0])
    V_id, V_held = Vt[keep].T, Vt[~keep].T

    last = {}  # least_squares asks for the Jacobian where it just evaluated the residual

    def fun(c):
        last["c"], last["r"] = c.copy(), problem.residual(problem.values(V_id @ c))
        return last["r"]

    def jac(c):
        theta = problem.values(V_id @ c)
        r = last["r"] if np.array_equal(last.get("c"), c) else problem.residual(theta)
        last["c_J"], last["J"] = c.copy(), problem.jacobian(theta, r)
        return last["J"] @ V_id

    fit = least_squares(
        fun,
        np.zeros(V_id.shape[1]),
        jac=jac,
        method="trf",
        loss=loss,
        f_scale=ROBUST_SCALE,
        x_scale=1.0,
        xtol=1e-10,
        ftol=1e-12,
        gtol=1e-10,
        max_nfev=max_iterations,
    )
    theta = problem.values(V_id @ fit.x)
    J = last["J"] if np.array_equal(last.get("c_J"), fit.x) else problem.jacobian(theta, fit.fun)
    sv = np.linalg.svd(J, compute_uv=False)
    k = V_id.shape[1]
    cond = float(sv[0] / sv[k - 1]) if k else float("inf")

    # covariance of z: identified directions scaled by the a-posteriori variance factor, held
    # directions at their prior (unit) scale
    Jc = J @ V_id
    dof = max(len(fit.fun) - k, 1)
    factor = float(fit.fun @ fit.fun) / dof
    cov_c = np.linalg.pinv(Jc.T @ Jc) * factor
    cov_z = V_id @ cov_c @ V_id.T + V_held @ V_held.T
    sigma = par.scales * np.sqrt(np.clip(np.diag(cov_z), 0.0, None))
    table = tuple(
        ParameterEstimate(n, u, float(a), float(b), float(b - a), float(s))
        for n, u, a, b, s in zip(par.names, par.units, par.nominal, theta, sigma)
    )
    meas = measurements.poses
    calibrated = par.platform_of(theta).replace(
        name=f"{platform.name}-calibrated",
        description=f"{platform.name} calibrated ({parameters}, model {model}{_options_text(make_model)}) "
        f"from {len(measurements)} measurements in {measurements.source}",
    )
    return CalibrationResult(
        platform=calibrated,
        parameters=table,
        residuals_before=Residuals.of(problem.predict(par.nominal), meas),
        residuals_after=Residuals.of(problem.predict(theta), meas),
        singular_values=sv,
        condition_number=cond,
        unidentifiable=_held_combinations(par.names, V_held, sv0[~keep], sv0[0]),
        converged=bool(fit.status > 0),
        message=str(fit.message),
        model=model,
        model_options=dict(make_model.keywords),
        n_measured=measurements.count,
        evaluations=problem.evaluations,
        frame=par.frame_of(theta),
    )


class _Problem:
    """The residual and its forward-difference Jacobian over the whole data set."""

    def __init__(self, par: Parametrisation, data: Measurements, make_model, sigma):
        self.par = par
        self.data = data
        self.make_model = make_model  # platform -> model (a model class, or a model_factory)
        self.mask = data.measured
        self.weights = np.broadcast_to(1.0 / sigma, data.poses.shape)[self.mask]
        self.evaluations = 0

    def values(self, z) -> np.ndarray:
        """Parameters (in their units) from scaled coordinates ``z``."""
        return self.par.nominal + self.par.scales * z

    def poses(self, theta) -> np.ndarray:
        """Poses of P the model predicts at the measured inputs, shape (n, 6), mm and deg."""
        self.evaluations += 1
        model = self.make_model(self.par.platform_of(theta))
        return model.forward(self.data.actuators, check_limits=False).reshape(-1, 6)

    def predict(self, theta, poses=None) -> np.ndarray:
        """What the instrument reads, shape (n, 6)."""
        poses = self.poses(theta) if poses is None else poses
        return instrument_reading(poses, self.par.frame_of(theta))

    def residual(self, theta, poses=None) -> np.ndarray:
        return (self.predict(theta, poses) - self.data.poses)[self.mask] * self.weights

    def jacobian(self, theta, r) -> np.ndarray:
        """∂r/∂z by forward differences, shape (measured components, parameters)."""
        par = self.par
        J = np.empty((len(r), par.size))
        base_poses = None
        for m in range(par.size):
            step = FD_STEP * par.scales[m]
            t = theta.copy()
            t[m] += step
            if m < par.n_platform:
                J[:, m] = (self.residual(t) - r) / FD_STEP
            else:  # the instrument frame needs no new forward solve
                if base_poses is None:
                    base_poses = self.poses(theta)
                J[:, m] = (self.residual(t, base_poses) - r) / FD_STEP
        return J


def _options_text(make_model) -> str:
    """E.g. ``", shear=True"`` (the model's options for the calibrated platform's description)."""
    return "".join(f", {k}={v!r}" for k, v in make_model.keywords.items())


def _held_combinations(names, V_held, singular_values, largest) -> tuple[str, ...]:
    """Names of the held directions, weakest first.

    Directions with numerically zero singular values (no effect on the data at all) span a
    space whose SVD basis is arbitrary; they are named in the sparsest basis of that space
    (reduced echelon form: each has one parameter no other one has), e.g. one base joint
    coordinate along a rail each, not a mixture.
    """
    zero = singular_values < ZERO * largest
    out = []
    N = V_held[:, zero]
    if N.shape[1]:
        # pivot on the instrument frame first: its gauges then read "frame.rx + …"
        prefer = np.where(np.char.startswith(np.array(names), "frame."), 10.0, 1.0)
        _, _, piv = qr((N * prefer[:, None]).T, pivoting=True)
        basis = N @ np.linalg.inv(N[piv[: N.shape[1]], :])
        out += sorted(_name_combination(names, v, 0.0) for v in basis.T)
    order = np.argsort(singular_values[~zero])
    out += [_name_combination(names, v, s) for v, s in zip(V_held[:, ~zero].T[order], singular_values[~zero][order])]
    return tuple(out)


def _name_combination(names, v, singular_value) -> str:
    """E.g. ``"leg1.base_z - 0.98 leg1.length (singular value 0.42)"`` (largest coefficient 1)."""
    v = v / np.abs(v).max() * np.sign(v[np.argmax(np.abs(v))])
    big = np.argsort(-np.abs(v))
    terms = [k for k in big if abs(v[k]) >= 0.2][:6]
    text = names[terms[0]] + "".join(f" {'-' if v[k] < 0 else '+'} {abs(v[k]):.2f} {names[k]}" for k in terms[1:])
    more = len([k for k in big if abs(v[k]) >= 0.2]) - len(terms)
    why = "no effect on the data" if singular_value == 0.0 else f"singular value {singular_value:.2g}"
    return text + (f" ... ({more} more)" if more > 0 else "") + f" ({why})"


__all__ = ["calibrate", "LOSSES"]
