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

* :func:`make_step_sums` — the step's sums over spheres (the contacts' work, the momentum and
  Σv² after the kick) formed sphere by sphere inside the kick loop from the kick it has just
  computed, instead of in a loop of their own (or in the force loop, which computed every
  sphere's kick a second time).  The sums keep their order (sphere 0 first) and every term is the
  same expression, so every bit is the same.

The first two are only for columns whose particle loops are unrolled (:data:`.features.UNROLL_PARTICLES_MAX`);
longer columns keep the plain loops.
"""

import functools
from typing import Any

import warp as wp

from .features import KernelFeatures

__all__ = ["make_overlap_peak", "make_contact_flags", "make_step_sums", "FLAG_BITS_MAX"]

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
def make_step_sums(features: KernelFeatures):
    """``step_sums(i, vel_i, kick, force_i, vf, vmid_below, dt, work, p, v2) -> (work, p, v2,
    vmid)``: sphere ``i``'s terms of the step's sums, added in, from its velocity before the kick
    ``vel_i`` [m/s] and the kick itself ``kick`` [m/s] (the kick loop's own value).

    ``work`` [J] gains the work of the contact below sphere ``i`` over the step, F_i·(v_mid,below −
    v_mid,i)·dt (``vf``, the floor's velocity [m/s], below sphere 0), v_mid = v + kick/2 the
    velocity at mid-kick [m/s]; ``p`` [m/s] and ``v2`` [m²/s²] gain the velocity after the kick,
    ``vel_i + kick`` (the kick loop's new velocity, the same operation), and its square (energy
    work and the momentum peak only, each only where the features keep it).
    """
    f64 = wp.float64
    ENERGY = "energy" in features.steps
    MOMENTUM = "momentum_peak" in features.steps

    def step_sums(i: int, vel_i: Any, kick: Any, force_i: Any, vf: Any, vmid_below: Any, dt: f64, work: f64, p: f64, v2: f64):
        vmid = vel_i + type(vel_i)(0.5) * kick
        if wp.static(ENERGY):
            if i == 0:
                work = work + f64(force_i) * f64(vf - vmid) * dt
            else:
                work = work + f64(force_i) * f64(vmid_below - vmid) * dt
        if wp.static(MOMENTUM):
            v_new = vel_i + kick
            p = p + f64(v_new)
            v2 = v2 + f64(v_new) * f64(v_new)
        return work, p, v2, vmid

    tag = f"{'energy' if ENERGY else 'no_energy'}_{'momentum' if MOMENTUM else 'no_momentum'}"
    return wp.func(step_sums, name=f"colsim_step_sums_{tag}")
