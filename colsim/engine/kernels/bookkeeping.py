"""Per-step bookkeeping of the one-thread kernel, in forms whose cost is what they measure.

The diagnostics that need step resolution (the overlap maximum, collision counting) run at every
step over every contact, so their form decides their cost.  Written as a chain — one running
maximum or one branch per contact — they are N dependent operations per step, several cycles
each, and cost as much as the step itself.  Here:

* :func:`make_overlap_peak` — the running overlap maximum raised by this step's overlaps [m] (the
  floor's and every pair's) as a balanced tree in the state's precision: depth log₂ N instead of
  N, one hardware ``max`` per node and no conversion to float64 per contact.  The chain it replaces
  is ``m = fmax(m, x)`` (Warp's ``max``: NaN is "missing", a tie keeps ``m``).  Each leaf forms
  ``x > m ? x : m`` — ``fmax(m, x)`` exactly while ``m`` is not NaN (the maximum starts at +0 and
  only ever takes a larger value) — so every leaf is a number ≥ m, and the tree's maximum of them is
  the chain's result whatever the grouping: numbers that compare equal have one bit pattern, except
  zero, which can then only be m's own +0.  Rounding float32 to float64 is exact and monotonic,
  so the float32 maximum converted once equals the maximum of the converted values.
* :func:`make_contact_flags` — the touching flags of a column's contacts as the bits of one
  integer (registers, not N flags), and the step's separations (contacts touching at the last step
  and not now) counted without a branch per contact.  Counts are exact integers in float64, so
  adding the step's count at once equals adding 1 per separation.
* :func:`make_momentum_peak` — the largest momentum after a kick and Σv² at it, with Σv² formed
  only at a step that raises the peak.

The contacts' work is not kept per step at all: it is a function of the state and the floor's
work (``make_contact_work`` in sample.py), formed at the samples.

The first two are only for columns whose particle loops are unrolled (:data:`.features.UNROLL_PARTICLES_MAX`);
longer columns keep the plain loops.
"""

import functools
from typing import Any

import warp as wp

from .features import KernelFeatures

__all__ = ["make_overlap_peak", "make_contact_flags", "make_momentum_peak", "FLAG_BITS_MAX"]

FLAG_BITS_MAX = 62
"""Most contacts whose touching flags one integer (int64) holds."""


@functools.cache
def make_overlap_peak(features: KernelFeatures):
    """``overlap_peak(n, m, d0, ov)``: the running maximum ``m`` [m] raised to the largest of the
    floor overlap ``d0`` [m] and the pair overlaps ``ov[1 … n−1]`` [m] of this step, in the state's
    precision (a balanced tree of maxima)."""
    return _max_range(0, features.particle_max, features.uniform_particles, features.precision)


def _max_range(lo: int, hi: int, uniform: bool, precision: str):
    tag = f"{lo}_{hi}_{'uniform' if uniform else 'mixed'}_{precision}"
    if hi - lo == 1:
        index = lo

        def leaf(n: int, m: Any, d0: Any, ov: Any):
            value = d0
            if wp.static(index > 0):
                value = ov[wp.static(index)]
            raised = wp.where(value > m, value, m)  # NaN (and a missing sphere) leave m
            if wp.static(index > 0 and not uniform):
                raised = wp.where(wp.static(index) < n, raised, m)
            return raised

        return wp.func(leaf, name=f"colsim_overlap_peak_{tag}")
    mid = (lo + hi) // 2
    left = _max_range(lo, mid, uniform, precision)
    right = _max_range(mid, hi, uniform, precision)

    def node(n: int, m: Any, d0: Any, ov: Any):
        a = wp.static(left)(n, m, d0, ov)
        b = wp.static(right)(n, m, d0, ov)
        return wp.where(b > a, b, a)

    return wp.func(node, name=f"colsim_overlap_peak_{tag}")


@functools.cache
def make_contact_flags(features: KernelFeatures):
    """``(flags_load, flags_store, separations)``: the touching flags of a column's contacts as the
    bits of one int64 (bit i: contact i, 0 the floor).

    ``flags_load(state_touching, c, n) -> int64`` and ``flags_store(state_touching, c, n, flags)``
    move them between the state's per-contact int32 flags and the integer; ``separations(n, d0, ov,
    flags) -> (count, flags)`` compares them with this step's overlaps (touching: overlap > 0) and
    returns the number of contacts that separated and the new flags.
    """
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles
    i64 = wp.int64

    def flags_load(touching: wp.array2d(dtype=wp.int32), c: int, n: int) -> wp.int64:
        flags = i64(0)
        for i in range(wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                if touching[i, c] == 1:
                    flags = flags | (i64(1) << i64(i))
        return flags

    def flags_store(touching: wp.array2d(dtype=wp.int32), c: int, n: int, flags: wp.int64):
        for i in range(wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                touching[i, c] = int((flags >> i64(i)) & i64(1))

    def separations(n: int, d0: Any, ov: Any, flags: wp.int64):
        zero = type(d0)(0.0)
        now = wp.where(d0 > zero, i64(1), i64(0))
        for i in range(1, wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                now = now | (wp.where(ov[i] > zero, i64(1), i64(0)) << i64(i))
        return wp.bit_count(flags & ~now), now

    tag = f"{NMAX}_{'uniform' if UNIFORM else 'mixed'}"
    return (wp.func(flags_load, name=f"colsim_flags_load_{tag}"), wp.func(flags_store, name=f"colsim_flags_store_{tag}"),
            wp.func(separations, name=f"colsim_separations_{tag}_{features.precision}"))


@functools.cache
def make_momentum_peak(features: KernelFeatures):
    """``momentum_peak(n, vel, f0, kick_per_force, gravity_kick, p_max, p_v2) -> (p_max, p_v2)``:
    after a step's kick, the column's momentum peak — the largest Σv [m/s] of its velocities
    ``vel`` and Σv² [m²/s²] there (the effective restitution, docs/physics.md §6).

    The peak moves only at a step whose kick raises the column's momentum: Σ of the kicks
    telescopes to F₀·dt/m − N·g·dt (the floor's force ``f0`` [N], ``kick_per_force`` = dt/m,
    ``gravity_kick`` = g·dt; the contacts' forces between spheres cancel), so a step with
    F₀·dt/m ≤ N·g·dt cannot raise it.  Without gravity the momentum is constant once the floor
    contact ends while the contacts inside the column still trade energy; Σv would then wander by
    its rounding along that plateau and pick any step of it (e_eff of float32 and float64 differed
    by up to 5.5e-4 for N ≥ 7); this way the peak is the plateau's first step.  Only those
    steps form Σv, and only a new peak forms Σv²; each sum runs sphere 0 first in float64.
    """
    f64 = wp.float64
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles
    GRAVITY = features.gravity

    def momentum_peak(n: int, vel: Any, f0: Any, kick_per_force: Any, gravity_kick: Any, p_max: f64, p_v2: f64):
        rising = f0 * kick_per_force > type(f0)(0.0)
        if wp.static(GRAVITY):
            rising = f0 * kick_per_force > type(f0)(n) * gravity_kick
        if rising:
            p = f64(0.0)
            for i in range(wp.static(NMAX)):
                if wp.static(UNIFORM) or i < n:
                    p = p + f64(vel[i])
            if p > p_max:
                p_max = p
                v2 = f64(0.0)
                for i in range(wp.static(NMAX)):
                    if wp.static(UNIFORM) or i < n:
                        v2 = v2 + f64(vel[i]) * f64(vel[i])
                p_v2 = v2
        return p_max, p_v2

    tag = f"{NMAX}_{'uniform' if UNIFORM else 'mixed'}_{features.precision}_{'g' if GRAVITY else 'nog'}"
    return wp.func(momentum_peak, name=f"colsim_momentum_peak_{tag}")
