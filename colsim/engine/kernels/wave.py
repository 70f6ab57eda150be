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


@wp.func
def track_peak(particle_acc: Any, peak: int, when: int, i: int, c: int, value: wp.float64, t: wp.float64):
    """Keep the largest ``value`` so far (and, in slot ``when``, its time [s])."""
    if value > particle_acc[peak, i, c]:
        particle_acc[peak, i, c] = value
        particle_acc[when, i, c] = t


@wp.func
def track_pulse(particle_acc: Any, peak: int, i: int, c: int, value: wp.float64, t: wp.float64):
    """The leading pulse's peak and its time: the largest ``value`` until it falls below
    PULSE_DROP of it; the peak is then stored negated to mark the pulse as passed."""
    largest = particle_acc[peak, i, c]
    if largest >= wp.float64(0.0):
        if value > largest:
            particle_acc[peak, i, c] = value
            particle_acc[peak + 1, i, c] = t
        elif value < wp.float64(PULSE_DROP) * largest:
            particle_acc[peak, i, c] = -largest


@functools.cache
def make_sphere_wave_tracker():
    """A Warp function updating the wave accumulators of sphere ``i`` of column ``c`` at time ``t``
    [s] from the forces [N] of its contacts below and above and its velocity [m/s]."""
    f64 = wp.float64
    P_ARRIVAL, P_FRONT = PARTICLE_SLOTS.index("arrival_time"), PARTICLE_SLOTS.index("front_time")
    P_FORCE_PEAK, P_VELOCITY_PEAK = PARTICLE_SLOTS.index("force_peak"), PARTICLE_SLOTS.index("velocity_peak")
    P_PULSE_FORCE, P_PULSE_VELOCITY = PARTICLE_SLOTS.index("pulse_force_peak"), PARTICLE_SLOTS.index("pulse_velocity_peak")
    P_CONTACT = PARTICLE_SLOTS.index("contact_force_peak")

    def track_sphere(c: int, i: int, t: f64, force_below: Any, force_above: Any, vel: Any, wave_threshold: f64, front_velocity: f64,
                     particle_acc: Any):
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

    return wp.func(track_sphere, name="colsim_track_wave_sphere")


@functools.cache
def make_wave_tracker(features: KernelFeatures):
    """A Warp function updating the per-sphere wave accumulators of column ``c`` at time ``t``."""
    f64 = wp.float64
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles
    track_sphere = make_sphere_wave_tracker()

    def track_wave(c: int, n: int, t: f64, force: Any, vel: Any, wave_threshold: f64, front_velocity: f64,
                   particle_acc: Any):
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
def make_wave_gates():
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
    every bit.  ``wave_update(...)`` runs that update and returns the sphere's new gate.
    """
    f64 = wp.float64
    GateVector = wp.types.vector(length=WAVE_GATES, dtype=f64)
    P_ARRIVAL, P_FRONT = PARTICLE_SLOTS.index("arrival_time"), PARTICLE_SLOTS.index("front_time")
    P_FORCE_PEAK, P_VELOCITY_PEAK = PARTICLE_SLOTS.index("force_peak"), PARTICLE_SLOTS.index("velocity_peak")
    P_PULSE_FORCE, P_PULSE_VELOCITY = PARTICLE_SLOTS.index("pulse_force_peak"), PARTICLE_SLOTS.index("pulse_velocity_peak")
    P_CONTACT = PARTICLE_SLOTS.index("contact_force_peak")
    track_sphere = make_sphere_wave_tracker()

    @wp.func
    def below(hi: f64, threshold: f64):
        """The lesser of ``hi`` and a number strictly below ``threshold`` (by ARRIVAL_MARGIN of it,
        and 1e-300 for a zero threshold); ``hi`` where that number is NaN."""
        under = threshold - (wp.abs(threshold) * f64(ARRIVAL_MARGIN) + f64(1.0e-300))
        return wp.where(under < hi, under, hi)

    def wave_gate(c: int, i: int, wave_threshold: f64, front_velocity: f64, particle_acc: Any):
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

    wave_gate = wp.func(wave_gate, name="colsim_wave_gate")

    def wave_quiet(force_below: Any, force_above: Any, vel: Any, gate: GateVector) -> int:
        resultant = f64(wp.abs(force_below - force_above))
        speed = f64(wp.abs(vel))
        loud = (resultant > gate[0]) or (resultant < gate[1]) or (speed > gate[2]) or (speed < gate[3]) or (f64(force_below) > gate[4])
        return wp.where(loud, 0, 1)

    def wave_update(c: int, i: int, t: f64, force_below: Any, force_above: Any, vel: Any, wave_threshold: f64, front_velocity: f64,
                    particle_acc: Any):
        track_sphere(c, i, t, force_below, force_above, vel, wave_threshold, front_velocity, particle_acc)
        return wave_gate(c, i, wave_threshold, front_velocity, particle_acc)

    return (GateVector, wave_gate, wp.func(wave_quiet, name="colsim_wave_quiet"),
            wp.func(wave_update, name="colsim_wave_update"))
