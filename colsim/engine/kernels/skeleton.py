"""The parts of a chunk kernel that do not depend on its layout, written once: the sample/step
loop itself and the hooks a layout gives it (a column's constants, its accumulators and the types
of its local state are in :mod:`.column_data`).

Every layout (one thread per column in :mod:`.thread`, one block per column with a lane per
sphere in :mod:`.lanes`, one block per long column with several spheres per thread in
:mod:`.chain`) starts a launch by reading a column's per-column constants
(:data:`.structs.PARAMETERS`) and the accumulators its per-step bookkeeping keeps, runs the same
loop over sample intervals and steps, and ends by storing those accumulators back.
:func:`make_advance` builds that loop as one Warp function from a layout's :class:`Layout`
hooks (how it holds a column's state, how a step reaches the neighbours, how it sums over a
column); a layout's kernel only loads its state, calls the loop and stores the state.  Everything
the features leave out is compiled out with ``wp.static``.
"""

import functools
from typing import Any, NamedTuple

import warp as wp

from .column import make_column_funcs
from .column_data import make_skeleton
from .features import KernelFeatures
from .funcs import make_floor_step, tap_locate
from .status import STATUS_AT_REST, STATUS_NEGATIVE_FORCE, STATUS_NONFINITE, STATUS_RUNNING
from .structs import make_structs, real_type

__all__ = ["finite_flag", "block_sync", "Layout", "make_column_start", "make_block_reductions", "make_sample_checks", "make_advance"]


@wp.func
def finite_flag(check: wp.float64):
    """1 when ``check`` is finite, else 0."""
    result = int(1)
    if not wp.isfinite(check):
        result = 0
    return result


@wp.func_native("WP_TILE_SYNC();")
def block_sync():
    """Wait until every thread of the block gets here (a no-op for a block of one thread)."""
    ...


class Layout(NamedTuple):
    """What a kernel layout supplies to the sample/step loop of :func:`make_advance`: how it holds
    a column's state and how a step reaches the neighbours.

    ``lane`` is the thread's index in its column's block (always 0 with one thread per column);
    a decision every thread of a block must share (stop, freeze) comes from a tile value every
    lane sees.  The state travels as eight references ``(s, ov, vel, force, hist, touch,
    vel_below, force_above)`` typed by :attr:`state_types`: the bottom height s [m] (lane 0's),
    overlaps [m], velocities [m/s], contact forces [N] (with the force above the top sphere),
    contact histories, touching flags, and two exchange slots (the velocity of the sphere below a
    lane's first sphere, the force of the contact above its last sphere) for layouts that need
    them.  Each hook performs, sphere by sphere, the one-thread kernel's floating-point operations
    in its order.

    A tile built inside a function lives in shared memory until the function returns, and the
    next function's tiles reuse that memory; a fresh tile is written without waiting for the
    block, so every function that builds a tile starts with :func:`block_sync` (which is the wait
    that reassigning one tile in a loop of a single kernel body performs).

    Attributes:
        block: a column spread over a block of threads; collisions then count per lane and the
            accumulators are reduced over the block before they are stored.
        state_types: annotations of the eight state references.
        forces(lane, n, t, yf, vf, <state>, inv_m, g, half_dt, law_p, law_f, coef_p, coef_f,
            ov_max, collisions, last_sep, held) ->
            (d0, f0): contact forces of one step, the force above each sphere, and the
            per-contact bookkeeping (overlap maximum, separations); the floor's overlap d0 [m]
            and force f0 [N] (lane 0's).
        wave(c, lane, n, t, force, vel, threshold, front_velocity, particle_acc, held): wave arrival.
        record(c, lane, col, t_j, n, <state>, d0, f0, yf, inv_m, g, half_dt, d, d64, m64, start,
            law_p, law_f, coef_p, coef_f, ov_max, collisions, collisions_before, w_floor, scratch,
            series, acc): write sample ``col`` and its accumulators (the contacts' work among them,
            a function of the state and the floor's work ``w_floor``, sample.py).
        pulls(lane, n, force, repulsive_p, repulsive_f) -> int: 1 when a law that must only push
            pulls anywhere in the column.
        column_max(x) -> x: the maximum over the block (identity for one thread per column).
        broadcast(x) -> x: lane 0's value in every lane (identity for one thread per column).
        kick(lane, n, vel, force, force_above, vf, f0, kick_per_force, gravity_kick, dt, w_floor, p_max,
            p_v2): v += F dt/m − g dt (and the floor's work w_floor [J] += F₀·v_floor·dt, and the
            momentum peak: the largest Σv [m/s] after a kick and Σv² [m²/s²] there).
        heights_before(c, lane, n, s, ov, d, d64, scratch) -> (ȳ, Δ) [m] before the drift.
        drift(lane, n, s, ov, vel, vel_below, dtr): x += v dt in gap form.
        heights_after(c, lane, n, s, ov, d, d64, scratch, mc_before, dil_before) -> (ȳ, Δ before,
            ȳ, Δ after) [m].
        finite(c, lane, n, s, ov, vel, scratch) -> int: 0 when s + Σ(v_i + δ_i) is not finite.
        reduce(ov_max, collisions, collisions_before, last_sep) -> (ov_max, collisions,
            last_sep): the column's values of the per-lane accumulator shares.
        held_type: the annotation of ``held``, what a thread keeps across steps beyond the state
            and passes to ``forces`` and ``wave`` (the thread layout: its spheres' wave gates, a
            reference; ``int``, unused, by default).
        wave_type: the annotation of the wave accumulators ``wave`` receives: the kernel's
            ``particle_acc`` by default; the thread layout's gated columns pass the thread's own
            copy of theirs (a fixed-size array, column 0).
    """

    block: bool
    state_types: tuple
    forces: Any
    wave: Any
    record: Any
    pulls: Any
    column_max: Any
    broadcast: Any
    kick: Any
    heights_before: Any
    drift: Any
    heights_after: Any
    finite: Any
    reduce: Any
    held_type: Any = int
    wave_type: Any = wp.array3d(dtype=wp.float64)


def make_column_start(features: KernelFeatures):
    """``column_start(c, lane, sample_begin, sample_end, series, acc) -> int``: 0 for a running
    column, 1 for one at rest (it re-records its frozen state), −1 for a frozen one (its samples
    are blanked by lane 0 and the kernel returns)."""
    f64 = wp.float64
    A_STATUS = features.slot("status")
    blank_series = make_column_funcs(features).blank_series

    @wp.func
    def column_start(c: int, lane: int, sample_begin: int, sample_end: int, series: wp.array3d(dtype=f64), acc: wp.array2d(dtype=f64)):
        resting = int(0)  # 1: at rest (re-records its frozen state); 2: halted by a pulling force
        if acc[A_STATUS, c] == f64(STATUS_AT_REST):
            resting = 1
        elif acc[A_STATUS, c] != f64(STATUS_RUNNING):
            if lane == 0:
                blank_series(c, sample_begin, sample_begin, sample_end, series)
            resting = -1
        return resting

    return column_start


def make_block_reductions(features: KernelFeatures):
    """``(column_max, broadcast, reduce)`` over a column's block of threads through tiles (exact
    for maxima and counts)."""
    f64 = wp.float64
    OVERLAP = "overlap" in features.steps
    COLLISIONS = "collisions" in features.steps
    A_SEP = features.slot("last_separation")

    @wp.func
    def column_max(x: f64):
        block_sync()
        return wp.tile_extract(wp.tile_max(wp.tile(x)), 0)

    @wp.func
    def broadcast(x: int):
        block_sync()
        return wp.tile_extract(wp.tile(x), 0)

    @wp.func
    def reduce(ov_max: f64, collisions: f64, collisions_before: f64, last_sep: f64):
        block_sync()
        if wp.static(OVERLAP):
            ov_max = wp.tile_extract(wp.tile_max(wp.tile(ov_max)), 0)
        if wp.static(COLLISIONS):
            collisions = collisions_before + wp.tile_extract(wp.tile_sum(wp.tile(collisions)), 0)
            if wp.static(A_SEP >= 0):
                last_sep = wp.tile_extract(wp.tile_max(wp.tile(last_sep)), 0)
        return ov_max, collisions, last_sep

    return column_max, broadcast, reduce


def make_sample_checks(features: KernelFeatures, layout: Layout):
    """``sample_checks(c, lane, n, j, t_j, sample_begin, sample_end, rest_window, resting, force,
    repulsive_p, repulsive_f, start, taps, period, tau, last_sep, series, acc) -> resting``: the
    checks made once per sample, after it is recorded — a pulling force freezes the column
    (resting 2), the at-rest test (resting 1) — decided for the whole block."""
    f64 = wp.float64
    _, freeze_column, rest_reached, _, _ = make_column_funcs(features)
    COLLISIONS = "collisions" in features.steps
    REST = features.rest
    SIGN_CHECK = any(not law.attractive for law in features.laws)
    FORCE = layout.state_types[3]
    pulls, column_max, broadcast = layout.pulls, layout.column_max, layout.broadcast

    @wp.func
    def sample_checks(c: int, lane: int, n: int, j: int, t_j: f64, sample_begin: int, sample_end: int, rest_window: f64, resting: int,
                      force: FORCE, repulsive_p: int, repulsive_f: int, start: f64, taps: int, period: f64, tau: f64, last_sep: f64,
                      series: wp.array3d(dtype=f64), acc: wp.array2d(dtype=f64)):
        if wp.static(SIGN_CHECK):
            # a law that must only push but pulls: freeze and flag the column (checked
            # once per sample, so it costs nothing per step)
            if pulls(lane, n, force, repulsive_p, repulsive_f) == 1:
                if lane == 0:
                    freeze_column(c, f64(STATUS_NEGATIVE_FORCE), t_j, j + 1, sample_begin, sample_end, series, acc)
                resting = 2
        if wp.static(REST):
            # at rest: KE ≤ 1e-5 KE_max and no separation for rest_window after the last
            # tap; from then on the column only re-records its frozen state
            if resting == 0:
                quiet_since = f64(-1.0e300)
                if wp.static(COLLISIONS):
                    quiet_since = column_max(last_sep)
                reached = int(0)
                if lane == 0:
                    reached = rest_reached(c, t_j, rest_window, quiet_since, start, taps, period, tau, acc)
                resting = broadcast(reached)
        return resting

    return sample_checks


def make_advance(features: KernelFeatures, layout: Layout):
    """The sample/step loop every layout runs, written once: a column's constants and
    accumulators, then for every sample interval its steps (floor motion, the layout's forces,
    per-step bookkeeping, the sample and its checks at the first step, kick, drift, Poincaré
    samples), the non-finite test, and the accumulators stored back.  The layout's
    :class:`Layout` hooks supply the step; the kernel loads and stores the state around it."""
    real = real_type(features.precision)
    f64 = wp.float64
    Params, _, _, _ = make_structs(features.precision, features.history_size, features.coefficient_count)
    column_constants, load_accumulators, store_accumulators = make_skeleton(features)
    _, freeze_column, _, poincare_time, poincare_store = make_column_funcs(features)
    sample_checks = make_sample_checks(features, layout)
    MOVING = features.floor != "fixed"
    floor_step = make_floor_step(features.floor if MOVING else "half_sine")
    BLOCK = layout.block
    FLOOR_PEAK = "floor_peak" in features.steps
    WAVE = "wave" in features.steps
    POINCARE = features.poincare_phases > 0
    S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE = layout.state_types
    HELD = layout.held_type
    WAVE_ACC = layout.wave_type
    forces, wave, record, kick, heights_before, drift, heights_after, finite, reduce = (
        layout.forces, layout.wave, layout.record, layout.kick, layout.heights_before, layout.drift, layout.heights_after,
        layout.finite, layout.reduce)

    @wp.func
    def advance(c: int, lane: int, n: int, resting: int, params: Params, sample_begin: int, sample_end: int, sample_last: int,
                interval: f64, wave_threshold: real, poincare_phase: wp.array(dtype=f64), rest_window: f64,
                scratch: wp.array3d(dtype=f64), series: wp.array3d(dtype=f64), acc: wp.array2d(dtype=f64),
                particle_acc: WAVE_ACC, poincare: wp.array3d(dtype=f64),
                s: S, ov: OV, vel: VEL, force: FORCE, hist: HIST, touch: TOUCH, vel_below: BELOW, force_above: ABOVE, held: HELD):
        zero = real(0.0)
        (d, d64, inv_m, m64, g, dt, dtr, half_dt, kick_per_force, gravity_kick, steps, law_p, law_f, coef_p, coef_f,
         amp, omega, tau, period, start, taps, repulsive_p, repulsive_f, front_velocity, rot_cos, rot_sin) = column_constants(params, c)
        ov_max, collisions, last_sep, ff_max, ff_time, fc_end, p_max, p_v2, w_floor, p_next = load_accumulators(c, acc)
        collisions_before = f64(0.0)
        if wp.static(BLOCK):
            # per-lane shares: maxima start from the column's value, collisions count this chunk's separations
            collisions_before = collisions
            collisions = f64(0.0)
        t_next = f64(1.0e300)
        if wp.static(POINCARE):
            t_next = poincare_time(p_next, taps, start, period, poincare_phase)

        for j in range(sample_begin, sample_end):
            t_j = f64(j) * interval
            tap = int(0)
            tap_begin = f64(0.0)
            if wp.static(MOVING):
                tap, tap_begin = tap_locate(t_j, tau, period, start)
            rot_valid = int(0)
            fs = f64(0.0)
            fc = f64(1.0)
            for k in range(steps):
                t = t_j + f64(k) * dt
                # ---- floor motion: exact sin/cos at the first in-tap step of a sample, then rotations
                yf = zero
                vf = zero
                if wp.static(MOVING):
                    y64, v64, tap, tap_begin, rot_valid, fs, fc = floor_step(t, tap, tap_begin, rot_valid, fs, fc, taps, tau, period, amp, omega,
                                                                             rot_cos, rot_sin)
                    yf = real(y64)
                    vf = real(v64)

                # ---- contact forces and per-contact bookkeeping (the layout's), then the floor's peak and the wave
                d0, f0 = forces(lane, n, t, yf, vf, s, ov, vel, force, hist, touch, vel_below, force_above, inv_m, g, half_dt,
                                law_p, law_f, coef_p, coef_f, ov_max, collisions, last_sep, held)
                if wp.static(FLOOR_PEAK):
                    if lane == 0:
                        if f64(f0) > ff_max:
                            ff_max = f64(f0)
                            ff_time = t
                        if f0 > zero:
                            fc_end = t
                if wp.static(WAVE):
                    wave(c, lane, n, t, force, vel, f64(wave_threshold), front_velocity, particle_acc, held)

                if k == 0:
                    record(c, lane, j - sample_begin, t_j, n, s, ov, vel, force, hist, touch, vel_below, force_above, d0, f0, yf, inv_m, g,
                           half_dt, d, d64, m64, start, law_p, law_f, coef_p, coef_f, ov_max, collisions, collisions_before, w_floor,
                           scratch, series, acc)
                    resting = sample_checks(c, lane, n, j, t_j, sample_begin, sample_end, rest_window, resting, force, repulsive_p,
                                            repulsive_f, start, taps, period, tau, last_sep, series, acc)
                if j == sample_last or resting != 0:
                    break

                # ---- kick (v += a dt), drift (x += v dt) in gap form, Poincaré samples inside the step
                kick(lane, n, vel, force, force_above, vf, f0, kick_per_force, gravity_kick, dt, w_floor, p_max, p_v2)
                poincare_now = int(0)
                mc_before = f64(0.0)
                dil_before = f64(0.0)
                if wp.static(POINCARE):
                    if t_next < t + dt:
                        poincare_now = 1
                        mc_before, dil_before = heights_before(c, lane, n, s, ov, d, d64, scratch)
                drift(lane, n, s, ov, vel, vel_below, dtr)
                if wp.static(POINCARE):
                    if poincare_now == 1:
                        mc_before, dil_before, mc_after, dil_after = heights_after(c, lane, n, s, ov, d, d64, scratch, mc_before, dil_before)
                        if lane == 0:
                            poincare_store(c, p_next, t_next, t, dt, mc_before, mc_after, dil_before, dil_after, d64, poincare)
                        p_next = p_next + 1
                        t_next = poincare_time(p_next, taps, start, period, poincare_phase)

            if resting == 2:
                break
            if j < sample_last and resting == 0:
                if finite(c, lane, n, s, ov, vel, scratch) == 0:
                    if lane == 0:
                        freeze_column(c, f64(STATUS_NONFINITE), f64(j + 1) * interval, j + 1, sample_begin, sample_end, series, acc)
                    break

        ov_max, collisions, last_sep = reduce(ov_max, collisions, collisions_before, last_sep)
        if lane == 0:
            store_accumulators(c, acc, ov_max, collisions, last_sep, ff_max, ff_time, fc_end, p_max, p_v2, w_floor, p_next)

    return advance
