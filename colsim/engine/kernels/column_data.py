"""What a chunk kernel reads and keeps per column, whatever its layout: the column's constants
(from :data:`.structs.PARAMETERS`, with the arithmetic on them — dt in the state's precision,
half a step, the kick per newton, the gravity kick, the floor's rotation per step — done once,
in one order, for every layout), the accumulators its per-step bookkeeping keeps (loaded at the
start of a launch and stored at its end), and the Warp types of a thread's local state.
:mod:`.skeleton`'s loop uses them; the layouts (:mod:`.thread`, :mod:`.lanes`, :mod:`.chain`)
use the local-state types for their hooks.
"""

import functools
from typing import Any, NamedTuple

import warp as wp

from .features import KernelFeatures
from .structs import make_structs, real_type

__all__ = ["Skeleton", "make_skeleton", "LocalState", "local_state"]


class Skeleton(NamedTuple):
    """The layout-independent Warp functions of one feature set.

    Attributes:
        column_constants(params, c) -> ``(d, d64, inv_m, m64, g, dt, dtr, half_dt, kick_per_force,
            gravity_kick, steps, law_p, law_f, coef_p, coef_f, amp, omega, tau, period, start, taps,
            repulsive_p, repulsive_f, front_velocity, rot_cos, rot_sin)``: column ``c``'s constants —
            d [m] (state precision and float64), 1/m [1/kg], m [kg], g [m/s²] (0 without gravity),
            dt [s] (float64 and state precision), dt/2, dt/m [m/(N s)], g·dt [m/s], steps per
            sample, law indices and coefficients, floor a [m], ω [rad/s], τ [s], T [s], first tap
            [s], taps, the repulsive flags (0 unless a law must only push), the main-front speed
            [m/s] (0 without wave tracking) and cos/sin of ω·dt (1, 0 for a fixed floor).
        load_accumulators(c, acc) -> ``(ov_max, collisions, last_sep, ff_max, ff_time, fc_end,
            p_max, p_v2, w_floor, p_next)``: the per-step accumulators the features keep (0 for
            those they do not).  (The contacts' work is not one: the sample forms it from the
            state, sample.py.)
        store_accumulators(c, acc, ov_max, collisions, last_sep, ff_max, ff_time, fc_end, p_max,
            p_v2, w_floor, p_next): the same, stored back.
    """

    column_constants: Any
    load_accumulators: Any
    store_accumulators: Any


@functools.cache
def make_skeleton(features: KernelFeatures) -> Skeleton:
    """Build (once per feature set) the functions every layout of its kernel shares."""
    return Skeleton(_make_column_constants(features), *_make_accumulators(features))


def _make_column_constants(features: KernelFeatures):
    """``column_constants(params, c)`` of a feature set (see :class:`Skeleton`)."""
    real = real_type(features.precision)
    f64 = wp.float64
    Params, _, _, _ = make_structs(features.precision, features.history_size, features.coefficient_count)
    GRAVITY = features.gravity
    MOVING = features.floor != "fixed"
    SIGN_CHECK = any(not law.attractive for law in features.laws)
    WAVE = "wave" in features.steps

    @wp.func
    def column_constants(params: Params, c: int):
        zero = real(0.0)
        d = params.diameter[c]
        d64 = f64(d)
        inv_m = params.mass_inverse[c]
        m64 = params.mass[c]
        g = zero
        if wp.static(GRAVITY):
            g = params.gravity[c]
        dt = params.dt[c]
        dtr = real(dt)
        half_dt = real(0.5) * dtr
        kick_per_force = inv_m * dtr  # velocity change per newton of net force over one step [m/(N s)]
        gravity_kick = g * dtr
        steps = params.steps[c]
        law_p = params.law_pair[c]
        law_f = params.law_floor[c]
        coef_p = params.coefficients_pair[c]
        coef_f = params.coefficients_floor[c]
        amp = params.floor_amplitude[c]
        omega = params.floor_omega[c]
        tau = params.floor_duration[c]
        period = params.floor_period[c]
        start = params.floor_start[c]
        taps = params.floor_taps[c]
        repulsive_p = 0
        repulsive_f = 0
        if wp.static(SIGN_CHECK):
            repulsive_p = params.repulsive_pair[c]
            repulsive_f = params.repulsive_floor[c]
        front_velocity = f64(0.0)
        if wp.static(WAVE):
            front_velocity = params.front_velocity[c]
        rot_cos = f64(1.0)
        rot_sin = f64(0.0)
        if wp.static(MOVING):
            rot_cos = wp.cos(omega * dt)
            rot_sin = wp.sin(omega * dt)
        return (d, d64, inv_m, m64, g, dt, dtr, half_dt, kick_per_force, gravity_kick, steps, law_p, law_f, coef_p, coef_f,
                amp, omega, tau, period, start, taps, repulsive_p, repulsive_f, front_velocity, rot_cos, rot_sin)

    return column_constants


def _make_accumulators(features: KernelFeatures):
    """``(load_accumulators, store_accumulators)`` of a feature set (see :class:`Skeleton`)."""
    f64 = wp.float64
    steps_on = features.steps
    OVERLAP = "overlap" in steps_on
    COLLISIONS = "collisions" in steps_on
    FLOOR_PEAK = "floor_peak" in steps_on
    MOMENTUM = "momentum_peak" in steps_on
    ENERGY = "energy" in steps_on
    POINCARE = features.poincare_phases > 0
    slot = features.slot
    A_COLL, A_SEP, A_OVMAX = slot("collisions"), slot("last_separation"), slot("overlap_max")
    A_FFMAX, A_FFT, A_FCEND = slot("floor_force_max"), slot("floor_force_max_time"), slot("floor_contact_end")
    A_PMAX, A_PV2 = slot("momentum_max"), slot("momentum_max_v2")
    A_WF = slot("floor_work")
    A_PNEXT = slot("poincare_next")

    @wp.func
    def load_accumulators(c: int, acc: wp.array2d(dtype=f64)):
        ov_max = f64(0.0)
        if wp.static(OVERLAP):
            ov_max = acc[A_OVMAX, c]
        collisions = f64(0.0)
        last_sep = f64(0.0)
        if wp.static(COLLISIONS):
            collisions = acc[A_COLL, c]
            if wp.static(A_SEP >= 0):
                last_sep = acc[A_SEP, c]
        ff_max = f64(0.0)
        ff_time = f64(0.0)
        fc_end = f64(0.0)
        if wp.static(FLOOR_PEAK):
            if wp.static(A_FFMAX >= 0):
                ff_max = acc[A_FFMAX, c]
                ff_time = acc[A_FFT, c]
            if wp.static(A_FCEND >= 0):
                fc_end = acc[A_FCEND, c]
        p_max = f64(0.0)
        p_v2 = f64(0.0)
        if wp.static(MOMENTUM):
            p_max = acc[A_PMAX, c]
            p_v2 = acc[A_PV2, c]
        w_floor = f64(0.0)
        if wp.static(ENERGY):
            if wp.static(A_WF >= 0):
                w_floor = acc[A_WF, c]
        p_next = int(0)
        if wp.static(POINCARE):
            p_next = int(acc[A_PNEXT, c])
        return ov_max, collisions, last_sep, ff_max, ff_time, fc_end, p_max, p_v2, w_floor, p_next

    @wp.func
    def store_accumulators(c: int, acc: wp.array2d(dtype=f64), ov_max: f64, collisions: f64, last_sep: f64, ff_max: f64, ff_time: f64,
                           fc_end: f64, p_max: f64, p_v2: f64, w_floor: f64, p_next: int):
        if wp.static(OVERLAP):
            acc[A_OVMAX, c] = ov_max
        if wp.static(COLLISIONS):
            acc[A_COLL, c] = collisions
            if wp.static(A_SEP >= 0):
                acc[A_SEP, c] = last_sep
        if wp.static(FLOOR_PEAK):
            if wp.static(A_FFMAX >= 0):
                acc[A_FFMAX, c] = ff_max
                acc[A_FFT, c] = ff_time
            if wp.static(A_FCEND >= 0):
                acc[A_FCEND, c] = fc_end
        if wp.static(MOMENTUM):
            acc[A_PMAX, c] = p_max
            acc[A_PV2, c] = p_v2
        if wp.static(ENERGY):
            if wp.static(A_WF >= 0):
                acc[A_WF, c] = w_floor
        if wp.static(POINCARE):
            acc[A_PNEXT, c] = f64(p_next)

    return load_accumulators, store_accumulators


class LocalState(NamedTuple):
    """Warp types of a thread's state for ``length`` spheres: vectors and matrices (registers)
    when its loops are unrolled, fixed-size local arrays otherwise (``force`` has one entry more:
    the force of the contact above the last sphere); ``state`` annotates the eight state
    references of :class:`Layout`."""

    real: Any
    vec_c: Any
    ov: Any
    vel: Any
    force: Any
    hist: Any
    touch: Any
    state: tuple


@functools.cache
def local_state(features: KernelFeatures, length: int, unrolled: bool) -> LocalState:
    """The :class:`LocalState` of a thread holding ``length`` spheres."""
    real = real_type(features.precision)
    _, _, vec_h, vec_c = make_structs(features.precision, features.history_size, features.coefficient_count)
    if unrolled:
        shapes = (wp.types.vector(length=length, dtype=real), wp.types.vector(length=length, dtype=real),
                  wp.types.vector(length=length + 1, dtype=real), wp.types.matrix(shape=(length, features.history_size), dtype=real),
                  wp.types.vector(length=length, dtype=wp.int32))
        refs = tuple(wp.ref[t] for t in shapes)
    else:
        shapes = (wp.fixedarray(shape=length, dtype=real), wp.fixedarray(shape=length, dtype=real),
                  wp.fixedarray(shape=length + 1, dtype=real), wp.fixedarray(shape=length, dtype=vec_h),
                  wp.fixedarray(shape=length, dtype=wp.int32))
        refs = shapes  # local arrays reach a function by reference already
    return LocalState(real, vec_c, *shapes, (wp.ref[real], *refs, wp.ref[real], wp.ref[real]))
