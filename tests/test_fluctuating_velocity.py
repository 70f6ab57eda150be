"""The fluctuating velocity series √((1/N)Σ(vᵢ − v̄)²) [m/s] against its definition: NumPy's
spread of the sphere velocities the same run records, and exactly 0 for rigid motion (one
sphere, or a column falling freely before it meets the floor), on every kernel layout.

The kernel sums the velocities relative to the lowest sphere's: the one-pass form Σv²/N − v̄²
cancels to its rounding where the spheres move almost together and gives about √ε·|v| there
instead of 0."""

from __future__ import annotations

import numpy as np
import pytest

import colsim

TAPS = {"motion": "taps", "amplitude": 0.5, "frequency": 20.0, "relaxation": 0.02, "taps": 1}


def run(particles: int, *, floor=None, initial=None, duration: float, kernel: str = "thread", precision: str = "float64"):
    scene = colsim.Scene.from_dict(dict(
        column={"particles": particles}, floor=floor or {"motion": "fixed"}, initial=initial or {"state": "touching"},
        run={"duration": duration, "kernel": kernel, "precision": precision},
        record={"interval": 5e-4, "series": ["fluctuating_velocity", "sphere_velocity"], "spheres": list(range(1, particles + 1))}))
    result = colsim.simulate(scene, device="cpu")
    velocities = np.stack([result.series[f"sphere_velocity_{k}"][0] for k in range(1, particles + 1)])
    return result.series["fluctuating_velocity"][0], velocities


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_a_tapped_column_has_the_spread_of_its_sphere_velocities(precision):
    fluct, v = run(5, floor=TAPS, duration=0.06, precision=precision)
    want = v.std(axis=0)  # two-pass, population (1/N)
    eps = np.finfo(precision).eps
    np.testing.assert_allclose(fluct, want, rtol=1e3 * eps, atol=1e2 * eps * np.abs(v).max())
    assert want.max() > 0.05 * np.abs(v).max()  # the tap does spread the spheres' velocities


@pytest.mark.parametrize("kernel", ["thread", "lanes"])
def test_a_column_falling_freely_has_none_exactly(kernel):
    # released at rest 2 cm above the floor: the spheres touch without overlap, so no contact
    # pushes, and all fall with one velocity until t = √(2h/g) = 64 ms
    fluct, v = run(7, initial={"state": "release", "height": 0.02}, duration=0.05, kernel=kernel)
    assert np.all(v[0] < 0) and np.all(v == v[0])  # rigid motion, bit for bit
    assert np.abs(v[:, -1]).min() > 0.4
    assert np.all(fluct == 0.0)


def test_one_sphere_has_none_exactly():
    fluct, v = run(1, floor=TAPS, duration=0.06)
    assert np.abs(v).max() > 0.1
    assert np.all(fluct == 0.0)
