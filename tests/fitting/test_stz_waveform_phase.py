"""fitting.stz_waveform.phase_covariance: the covariance of a cycle aligned on the sample grid,
against its analytic value (a time shift uniform over one sampling interval dt has variance
dt^2 / 12), and the noise floor against the variance of noise interpolated between samples."""

import numpy as np
import pytest

from stzlab.fitting import stz_waveform as W


def test_a_ramp_shifted_over_one_sample_has_the_slope_squared_times_dt_squared_over_12():
    dt, slope = 0.1, 0.3  # s, MPa/s
    tau = np.linspace(-1.5, 8.5, 80, endpoint=False)
    c = W.phase_covariance(slope * tau, tau, dt)
    inner = slice(2, -2)  # away from the grid's ends, where interpolation clamps
    assert np.diag(c)[inner] == pytest.approx(slope**2 * dt**2 / 12, rel=0.15)
    assert np.linalg.matrix_rank(c[inner, inner], tol=1e-12 * slope**2) == 1  # one timing mode


def test_a_slip_within_one_sample_gives_its_grid_point_the_stress_drop_variance():
    """A drop d = 0.6 MPa between two grid points dt apart, shifted uniformly over ±dt/2: each of
    the two points stays on its level half the time and reads up to d/2 into the drop
    (uniformly) the other half, variance d^2/24 - (d/8)^2 = 5 d^2 / 192."""
    dt, drop = 0.1, 0.6
    tau = np.arange(-1.0, 1.0, dt)
    mean = np.where(tau < 0.05, 3.5, 3.5 - drop)  # the drop between tau = 0 and tau = 0.1
    var = np.diag(W.phase_covariance(mean, tau, dt))
    at = int(np.argmin(np.abs(tau - 0.1)))
    assert var[at] == pytest.approx(5 * drop**2 / 192, rel=0.1)
    assert var[at - 1] == pytest.approx(5 * drop**2 / 192, rel=0.1)
    assert var[at + 3] < 1e-20 and var[at - 4] < 1e-20  # flat parts do not move


def test_the_noise_floor_is_the_mean_variance_of_noise_interpolated_between_two_samples():
    """White noise of unit variance read at a uniform place between two samples."""
    rng = np.random.default_rng(0)
    f = rng.uniform(0, 1, 200_000)
    a, b = rng.normal(size=(2, f.size))
    assert W.NOISE_FLOOR == pytest.approx(np.var((1 - f) * a + f * b), rel=0.02)
