"""The wave feature's per-step bookkeeping (docs/physics.md §8 "wave arrival"): per sphere, the arrival
of the pulse (force threshold) and of the main front (speed threshold), overall peaks, the
leading pulse's peak, and every contact's peak force — compiled in only for wave scenes.
"""

import functools
from typing import Any

import warp as wp

from .features import KernelFeatures
from .status import PARTICLE_SLOTS

__all__ = ["PARTICLE_SLOTS", "PULSE_DROP", "WAVE_GATES", "make_wave_tracker", "make_sphere_wave_tracker", "make_wave_gates"]


PULSE_DROP = 0.9
"""The leading pulse has passed a sphere once its |v| (or |resultant force|) falls below this
fraction of the largest value since the pulse arrived."""


def acc_tag(particles: int | None) -> str:
    """The name suffix of the wave functions for accumulators of ``particles`` spheres held by the
    thread (a fixed-size array), or for the kernel's global ``particle_acc`` (None)."""
    return "global" if particles is None else f"local{particles}"


def acc_type(particles: int | None):
    """The Warp type of the wave accumulators: the kernel's ``particle_acc[k, sphere, column]``
    (None), or a thread's own ``PARTICLE_SLOTS × particles × 1`` fixed-size array of its column's.
    Each gets its own functions: Warp keys a generic function's overloads on the array kind, not
    on a fixed-size array's shape, so one generic function cannot serve two sizes."""
    if particles is None:
        return wp.array3d(dtype=wp.float64)
    return wp.fixedarray(dtype=wp.float64, shape=(len(PARTICLE_SLOTS), particles, 1))


@functools.cache
def _peak_trackers(particles: int | None):
    """``(track_peak, track_pulse)`` for the accumulators of :func:`acc_type` ``(particles)``."""
    f64 = wp.float64
    ACC = acc_type(particles)

    def track_peak(particle_acc: ACC, peak: int, when: int, i: int, c: int, value: f64, t: f64):
        """Keep the largest ``value`` so far (and, in slot ``when``, its time [s])."""
        if value > particle_acc[peak, i, c]:
            particle_acc[peak, i, c] = value
            particle_acc[when, i, c] = t

    def track_pulse(particle_acc: ACC, peak: int, i: int, c: int, value: f64, t: f64):
        """The leading pulse's peak and its time: the largest ``value`` until it falls below
        PULSE_DROP of it; the peak is then stored negated to mark the pulse as passed."""
        largest = particle_acc[peak, i, c]
        if largest >= f64(0.0):
            if value > largest:
                particle_acc[peak, i, c] = value
                particle_acc[peak + 1, i, c] = t
            elif value < f64(PULSE_DROP) * largest:
                particle_acc[peak, i, c] = -largest

    tag = acc_tag(particles)
    return wp.func(track_peak, name=f"colsim_track_peak_{tag}"), wp.func(track_pulse, name=f"colsim_track_pulse_{tag}")


@functools.cache
def make_sphere_wave_tracker(particles: int | None = None):
    """A Warp function updating the wave accumulators of sphere ``i`` of column ``c`` at time ``t``
    [s] from the forces [N] of its contacts below and above and its velocity [m/s]; the
    accumulators of :func:`acc_type` ``(particles)``."""
    f64 = wp.float64
    ACC = acc_type(particles)
    track_peak, track_pulse = _peak_trackers(particles)
    P_ARRIVAL, P_FRONT = PARTICLE_SLOTS.index("arrival_time"), PARTICLE_SLOTS.index("front_time")
    P_FORCE_PEAK, P_VELOCITY_PEAK = PARTICLE_SLOTS.index("force_peak"), PARTICLE_SLOTS.index("velocity_peak")
    P_PULSE_FORCE, P_PULSE_VELOCITY = PARTICLE_SLOTS.index("pulse_force_peak"), PARTICLE_SLOTS.index("pulse_velocity_peak")
    P_CONTACT = PARTICLE_SLOTS.index("contact_force_peak")

    def track_sphere(c: int, i: int, t: f64, force_below: Any, force_above: Any, vel: Any, wave_threshold: f64, front_velocity: f64,
                     particle_acc: ACC):
        resultant = f64(wp.abs(force_below - force_above))
        speed = f64(wp.abs(vel))
        if resultant >= wave_threshold and particle_acc[P_ARRIVAL, i, c] < f64(0.0):
            particle_acc[P_ARRIVAL, i, c] = t
        if speed >= front_velocity and particle_acc[P_FRONT, i, c] < f64(0.0):
            particle_acc[P_FRONT, i, c] = t
        track_peak(particle_acc, P_FORCE_PEAK, P_FORCE_PEAK + 1, i, c, resultant, t)
        track_peak(particle_acc, P_VELOCITY_PEAK, P_VELOCITY_PEAK + 1, i, c, speed, t)
        track_peak(particle_acc, P_CONTACT, P_CONTACT + 1, i, c, f64(force_below), t)
        if particle_acc[P_ARRIVAL, i, c] >= f64(0.0):
            track_pulse(particle_acc, P_PULSE_FORCE, i, c, resultant, t)
            track_pulse(particle_acc, P_PULSE_VELOCITY, i, c, speed, t)

    return wp.func(track_sphere, name=f"colsim_track_wave_sphere_{acc_tag(particles)}")


@functools.cache
def make_wave_tracker(features: KernelFeatures):
    """A Warp function updating the per-sphere wave accumulators of column ``c`` at time ``t``."""
    f64 = wp.float64
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles
    track_sphere = make_sphere_wave_tracker()

    def track_wave(c: int, n: int, t: f64, force: Any, vel: Any, wave_threshold: f64, front_velocity: f64,
                   particle_acc: wp.array3d(dtype=f64)):
        for i in range(wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                track_sphere(c, i, t, force[i], force[i + 1], vel[i], wave_threshold, front_velocity, particle_acc)

    return wp.func(track_wave, name=f"colsim_track_wave_{NMAX}_{'uniform' if UNIFORM else 'mixed'}")


WAVE_GATES = 5
"""Gates per sphere of :func:`make_wave_gates` (float64 each)."""

ARRIVAL_MARGIN = 1.0e-12
"""Relative amount by which a gate's arrival bound sits below its threshold (:func:`make_wave_gates`):
a strict comparison with it fires for every value the threshold's ``≥`` would (and, harmlessly,
for values within 1e-12 of it)."""


@functools.cache
def make_wave_gates(particles: int | None = None):
    """``(GateVector, wave_gate, wave_quiet, wave_update)``: the wave bookkeeping of one sphere
    with a gate in front of it, so that a step at which nothing of the sphere's changes costs
    five comparisons with values held by the thread instead of a dozen global loads and branches.

    ``wave_gate(c, i, wave_threshold, front_velocity, particle_acc) -> GateVector`` reads sphere
    ``i``'s accumulators once and forms bounds outside which :func:`make_sphere_wave_tracker`'s
    update could change something: for the resultant force [N], an upper bound ``hi`` (the least
    of its peak, the live pulse's peak and — while the pulse has not arrived — a number just below
    the arrival threshold, so that ``> hi`` covers the threshold's ``≥``) and a lower bound ``lo``
    (PULSE_DROP of the live pulse's peak, −∞ without one); the same two for the speed [m/s] (front
    velocity for the front's arrival; the pulse is live from the force's arrival until it passed);
    and the force of the contact below above its peak.  ``wave_quiet(force_below, force_above, vel,
    gate) -> int`` is 1 where the step's values lie inside every bound.  A gate may only be wider
    on the loud side: every value at which the update would change something lies outside it
    (every one of the update's tests is a comparison that fails for NaN, and so does every
    gate's), and an update run where nothing changes changes nothing, so the accumulators keep
    every bit.  ``wave_update(...)`` runs that update and returns the sphere's new gate.  The
    accumulators are those of :func:`acc_type` ``(particles)``.
    """
    f64 = wp.float64
    ACC = acc_type(particles)
    TAG = acc_tag(particles)
    GateVector = wp.types.vector(length=WAVE_GATES, dtype=f64)
    P_ARRIVAL, P_FRONT = PARTICLE_SLOTS.index("arrival_time"), PARTICLE_SLOTS.index("front_time")
    P_FORCE_PEAK, P_VELOCITY_PEAK = PARTICLE_SLOTS.index("force_peak"), PARTICLE_SLOTS.index("velocity_peak")
    P_PULSE_FORCE, P_PULSE_VELOCITY = PARTICLE_SLOTS.index("pulse_force_peak"), PARTICLE_SLOTS.index("pulse_velocity_peak")
    P_CONTACT = PARTICLE_SLOTS.index("contact_force_peak")
    track_sphere = make_sphere_wave_tracker(particles)

    @wp.func
    def below(hi: f64, threshold: f64):
        """The lesser of ``hi`` and a number strictly below ``threshold`` (by ARRIVAL_MARGIN of it,
        and 1e-300 for a zero threshold); ``hi`` where that number is NaN."""
        under = threshold - (wp.abs(threshold) * f64(ARRIVAL_MARGIN) + f64(1.0e-300))
        return wp.where(under < hi, under, hi)

    def wave_gate(c: int, i: int, wave_threshold: f64, front_velocity: f64, particle_acc: ACC):
        arrival = particle_acc[P_ARRIVAL, i, c]
        pulse_force = particle_acc[P_PULSE_FORCE, i, c]
        pulse_velocity = particle_acc[P_PULSE_VELOCITY, i, c]
        hi_f = particle_acc[P_FORCE_PEAK, i, c]
        hi_v = particle_acc[P_VELOCITY_PEAK, i, c]
        lo_f = -f64(wp.inf)
        lo_v = -f64(wp.inf)
        if arrival < f64(0.0):
            hi_f = below(hi_f, wave_threshold)
        if particle_acc[P_FRONT, i, c] < f64(0.0):
            hi_v = below(hi_v, front_velocity)
        if arrival >= f64(0.0):
            if pulse_force >= f64(0.0):
                hi_f = wp.min(hi_f, pulse_force)
                lo_f = f64(PULSE_DROP) * pulse_force
            if pulse_velocity >= f64(0.0):
                hi_v = wp.min(hi_v, pulse_velocity)
                lo_v = f64(PULSE_DROP) * pulse_velocity
        return GateVector(hi_f, lo_f, hi_v, lo_v, particle_acc[P_CONTACT, i, c])

    wave_gate = wp.func(wave_gate, name=f"colsim_wave_gate_{TAG}")

    def wave_quiet(force_below: Any, force_above: Any, vel: Any, gate: GateVector) -> int:
        resultant = f64(wp.abs(force_below - force_above))
        speed = f64(wp.abs(vel))
        loud = (resultant > gate[0]) or (resultant < gate[1]) or (speed > gate[2]) or (speed < gate[3]) or (f64(force_below) > gate[4])
        return wp.where(loud, 0, 1)

    def wave_update(c: int, i: int, t: f64, force_below: Any, force_above: Any, vel: Any, wave_threshold: f64, front_velocity: f64,
                    particle_acc: ACC):
        track_sphere(c, i, t, force_below, force_above, vel, wave_threshold, front_velocity, particle_acc)
        return wave_gate(c, i, wave_threshold, front_velocity, particle_acc)

    return (GateVector, wave_gate, wp.func(wave_quiet, name="colsim_wave_quiet"),
            wp.func(wave_update, name=f"colsim_wave_update_{TAG}"))
