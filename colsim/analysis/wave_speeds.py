"""Speeds from arrival times along a chain, and the chain theories they are compared with.

Pure functions of arrays and numbers: the dissertation's pairwise and end-to-end speeds (3.1),
the front's fitted speed over a span of spheres, the exponent of speed against pulse strength,
Hertz's contact stiffness, eq. (3.4)'s equivalent bilinear stiffness and the linear chain's
sound speed d√(K₁/m).  :mod:`colsim.analysis.wave` reads the device's records with them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .linear_fit import LinearFit, fit_line

__all__ = ["DISSERTATION_WAVE", "pairwise_speeds", "chain_speed", "middle_half", "upper_half", "front_speed", "mean_pairwise_speed",
           "mid_chain", "contact_is_leading", "strength_exponent", "hertz_stiffness", "equivalent_stiffness", "linear_chain_speed",
           "EquivalentStiffness", "equivalent_stiffness_report"]

DISSERTATION_WAVE = {"speed": 93.35, "particles": 40, "diameter": 0.008, "mass": 0.002, "theory": 94.66, "strength": 0.5,
                     "k_hertz": 6.9716e9, "k1_equivalent": 1.972e7, "speed_equivalent": 794.0, "speed_falcon": (557.0, 628.0)}
"""Dissertation §3.2: v₁^40 = 93.35 m/s for N = 40, d = 0.008 m, m = 0.002 kg, K₁ = 2.8e5 N/m
(d√(K₁/m) = 94.66 m/s), a/d = 0.5, with the 10⁻⁶ N threshold; K_H = 6.9716e9 N/m^1.5, K̂₁ = 1.972e7 N/m
and c ≈ 794 m/s by eq. (3.4) with α = 0.001d; Falcon et al. (1998) measured 557–628 m/s."""


def pairwise_speeds(times: np.ndarray, diameter: float) -> np.ndarray:
    """v_k^{k+1} = d/(t_{k+1} − t_k) [m/s] (3.1), shape (N − 1,), from arrival times [s] of shape (N,)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return diameter / np.diff(np.asarray(times, dtype=float))


def chain_speed(times: np.ndarray, diameter: float, first: int = 0, last: int | None = None) -> float:
    """v_first^last = (last − first)d/(t_last − t_first) [m/s] (0-based spheres; default v₁^N)."""
    times = np.asarray(times, dtype=float)
    last = len(times) - 1 if last is None else last
    span = times[last] - times[first]
    return float((last - first) * diameter / span) if span > 0 else math.nan


def middle_half(count: int) -> tuple[int, int]:
    """First and last sphere (0-based, inclusive) of the middle half of a chain of ``count``."""
    return count // 4, count - 1 - count // 4


def upper_half(count: int) -> tuple[int, int]:
    """First and last sphere (0-based, inclusive) of the upper half of a chain of ``count``."""
    return count // 2, count - 1


def front_speed(times: np.ndarray, diameter: float, span: tuple[int, int]) -> LinearFit:
    """Slope [m/s] of the sphere position k·d against its arrival time over ``span`` (0-based,
    inclusive): the front's speed, with a 95% interval.  Spheres the front never reached (NaN
    times) are left out; with fewer than two reached the fit is NaN (``points`` says how many)."""
    first, last = span
    k = np.arange(first, last + 1)
    times = np.asarray(times, dtype=float)[first:last + 1]
    try:
        return fit_line(times, k * diameter)
    except ValueError:  # fewer than two spheres reached (or all at one time)
        return LinearFit(math.nan, math.nan, math.nan, math.nan, math.nan, int(np.count_nonzero(np.isfinite(times))))


def mean_pairwise_speed(times: np.ndarray, diameter: float, span: tuple[int, int]) -> float:
    """Mean of v_k^{k+1} [m/s] over the pairs inside ``span`` (0-based, inclusive)."""
    first, last = span
    return float(np.mean(pairwise_speeds(np.asarray(times, dtype=float)[first:last + 1], diameter)))


def mid_chain(count: int) -> int:
    """The mid-chain sphere ⌊(N + 1)/2⌋ as a 0-based index, (N − 1) // 2; the contact just above
    it has index (N − 1) // 2 + 1 in the per-contact arrays (index 0: the floor)."""
    return (count - 1) // 2


def contact_is_leading(peak_time: float, arrival: np.ndarray, front: np.ndarray, sphere: int) -> bool:
    """Whether a contact's peak at ``peak_time`` [s], the contact above ``sphere`` (0-based), came
    with the leading pulse: after the pulse arrived at ``sphere`` and before the main front reached
    the sphere a quarter chain higher (``arrival``, ``front``: per-sphere times [s])."""
    count = len(front)
    limit = front[min(sphere + max(1, count // 4), count - 1)]
    return bool(arrival[sphere] <= peak_time <= limit)


def strength_exponent(amplitude: np.ndarray, speed: np.ndarray) -> LinearFit | None:
    """Fit of log(speed) against log(amplitude): the slope is the exponent p of speed ∝ amplitude^p
    (None with fewer than two distinct amplitudes)."""
    amplitude = np.asarray(amplitude, dtype=float)
    speed = np.asarray(speed, dtype=float)
    keep = (amplitude > 0) & (speed > 0) & np.isfinite(amplitude) & np.isfinite(speed)
    if len(np.unique(amplitude[keep])) < 2:
        return None
    return fit_line(np.log(amplitude[keep]), np.log(speed[keep]))


def hertz_stiffness(youngs_modulus: float, poisson_ratio: float, diameter: float) -> float:
    """K_H = (√d/3)·E/(1 − ν²) [N/m^1.5] of two identical spheres (§3.2, docs/physics.md §2)."""
    return math.sqrt(diameter) / 3.0 * youngs_modulus / (1.0 - poisson_ratio**2)


def equivalent_stiffness(k_hertz: float, diameter: float, fraction: float) -> float:
    """K̂₁ = K_H(αd)^{3/2}/(αd) = K_H√(αd) [N/m] (3.4): the secant of the Hertz curve at the
    overlap α = ``fraction``·d."""
    return k_hertz * math.sqrt(fraction * diameter)


def linear_chain_speed(diameter: float, stiffness: float, mass: float) -> float:
    """d√(K/m) [m/s]: long-wave speed of a chain of masses m [kg] and springs K [N/m] (3.3)."""
    return diameter * math.sqrt(stiffness / mass)


@dataclass(frozen=True)
class EquivalentStiffness:
    """Eq. (3.4) worked out for a chain, beside the dissertation's numbers.

    Attributes:
        fraction: α/d [-].  youngs_modulus [Pa], poisson_ratio [-], diameter [m], mass [kg].
        k_hertz: K_H [N/m^1.5] from E, ν, d.  k1: K̂₁ [N/m].  speed: d√(K̂₁/m) [m/s].
        modulus_implied: E/(1 − ν²) [Pa] that the dissertation's K_H = 6.9716e9 N/m^1.5 implies.
    """

    fraction: float
    youngs_modulus: float
    poisson_ratio: float
    diameter: float
    mass: float
    k_hertz: float
    k1: float
    speed: float
    modulus_implied: float


def equivalent_stiffness_report(fraction: float, youngs_modulus: float, poisson_ratio: float, diameter: float, mass: float) -> EquivalentStiffness:
    """K_H, K̂₁ (3.4) and the wave speed d√(K̂₁/m) they imply."""
    k_hertz = hertz_stiffness(youngs_modulus, poisson_ratio, diameter)
    k1 = equivalent_stiffness(k_hertz, diameter, fraction)
    return EquivalentStiffness(fraction, youngs_modulus, poisson_ratio, diameter, mass, k_hertz, k1, linear_chain_speed(diameter, k1, mass),
                               3.0 * DISSERTATION_WAVE["k_hertz"] / math.sqrt(diameter))
