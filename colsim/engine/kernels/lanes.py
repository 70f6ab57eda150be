"""The lanes kernel: one column spread over a block of threads, one lane per sphere.

For sweeps too small to fill a GPU with one thread per column (a few hundred columns leave an
H100's 270,000 thread slots nearly all idle), :func:`make_lanes_kernel` builds a kernel launched
with ``wp.launch_tiled(kernel, dim=[column_count], block_dim=L)``, L = :func:`lanes_width` (32 or
64).  Lane i holds sphere i: its velocity, the overlap and history of contact i (contact 0 is the
floor, whose overlap is ``y_floor − s``, s the bottom height held by lane 0), its touching flag
and its share of the accumulators.  Lanes ≥ N idle but reach every tile call.

Each step costs two exchanges through a block-wide tile (``wp.tile`` + ``wp.tile_extract``, one
value per lane in shared memory, L × 4 or 8 bytes): lane i evaluates contact i (overlap rate from
the velocity of lane i−1), takes the force of contact i+1 from lane i+1, kicks its velocity,
then takes the new velocity of lane i−1 to drift contact i — that velocity also gives the next
step's overlap rate.  Every lane performs the one-thread kernel's floating-point operations for
its sphere in the same order, so the state is bitwise that of :mod:`colsim.engine.kernels.thread`.  At a sample
the lanes' terms (gap, synchronised velocity, elastic energy) go into one tile, and every lane
sums them sphere by sphere in the one-thread kernel's order (:mod:`colsim.engine.kernels.sample`), so the
series are bitwise equal too; maxima and counts are reduced with ``wp.tile_max``/``wp.tile_sum``,
which is exact for them.  Control flow stays uniform over a block: every decision to stop (at
rest, pulling force, non-finite state) is made from tile values every lane sees.

Features the kernel does not carry (velocity Verlet, wave arrival, energy work, momentum peak,
per-sphere series, columns of more than :data:`LANES_PARTICLES_MAX` spheres) make
:func:`lanes_unsupported` name them; :func:`colsim.engine.launch.choose_kernel` then picks the
one-thread kernel.
"""

import functools

import warp as wp

from ...diagnostics import SPHERE_SERIES, series_base
from .features import KernelFeatures
from .funcs import make_law_dispatch, make_velocity_kick
from .sample import make_sample_recorder, make_sample_terms, sample_needs, sums_start
from .skeleton import Layout, block_sync, finite_flag, make_advance, make_block_reductions, make_column_start
from .structs import make_structs, real_type

__all__ = ["make_lanes_kernel", "lanes_width", "lanes_unsupported", "LANES_PARTICLES_MAX", "LANES_STEPS"]

LANES_PARTICLES_MAX = 64
"""Largest N the lanes kernel holds (two warps of lanes)."""

LANES_STEPS = frozenset({"overlap", "collisions", "floor_peak"})
"""Per-step bookkeeping the lanes kernel carries (see :data:`colsim.engine.kernels.features.STEP_FEATURES`)."""


def lanes_width(particle_max: int) -> int:
    """Lanes per column [-]: the smallest multiple of the 32-thread warp that holds N spheres."""
    return 32 * max(1, -(-particle_max // 32))


def lanes_unsupported(features: KernelFeatures) -> str | None:
    """Why a feature set cannot run on the lanes kernel, or None when it can."""
    if features.integrator != "leapfrog":
        return f"integrator {features.integrator}"
    if features.particle_max > LANES_PARTICLES_MAX:
        return f"N = {features.particle_max} > {LANES_PARTICLES_MAX}"
    extra = sorted(features.steps - LANES_STEPS)
    if extra:
        return "per-step " + ", ".join(extra)
    spheres = [name for name in features.series if series_base(name) in SPHERE_SERIES]
    if spheres:
        return "per-sphere series " + ", ".join(spheres)
    return None


def _lanes_types(features: KernelFeatures):
    """``(real, vec_h, vec_c, state)``: a lane's state is one sphere's scalars; ``state`` annotates
    the skeleton's eight state references."""
    real = real_type(features.precision)
    _, _, vec_h, vec_c = make_structs(features.precision, features.history_size, features.coefficient_count)
    r = wp.ref[real]
    return real, vec_h, vec_c, (r, r, r, r, wp.ref[vec_h], wp.ref[wp.int32], r, r)


def _lanes_forces(features: KernelFeatures):
    """Contact i of lane i (lane 0: the floor), the force of contact i+1 from lane i+1, and the
    per-contact bookkeeping."""
    real, vec_h, vec_c, (S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE) = _lanes_types(features)
    f64 = wp.float64
    law_force, _ = make_law_dispatch(features.laws)
    L = lanes_width(features.particle_max)
    OVERLAP = "overlap" in features.steps
    COLLISIONS = "collisions" in features.steps

    @wp.func
    def forces(lane: int, n: int, t: f64, yf: real, vf: real, s: S, ov: OV, vel: VEL, force: FORCE, hist: HIST, touch: TOUCH,
               vel_below: BELOW, force_above: ABOVE, inv_m: real, g: real, half_dt: real, law_p: int, law_f: int, coef_p: vec_c,
               coef_f: vec_c, ov_max: wp.ref[f64], collisions: wp.ref[f64], last_sep: wp.ref[f64], held: int):
        zero = real(0.0)
        active = lane < n
        law = law_p
        coef = coef_p
        if lane == 0:
            law = law_f
            coef = coef_f
        d0 = yf - s
        delta = ov
        rate = vel_below - vel
        if lane == 0:
            delta = d0
            rate = vf - vel
        force = zero
        if active:
            force, hist = law_force(law, delta, rate, hist, coef)
        block_sync()
        force_above = wp.tile_extract(wp.tile(real(force)), wp.min(lane + 1, L - 1))  # (real(): the value behind the reference)
        if lane + 1 >= n:
            force_above = zero

        # ---- per-contact bookkeeping a scene asked for
        if wp.static(OVERLAP):
            if active:
                ov_max = wp.max(ov_max, f64(delta))
        if wp.static(COLLISIONS):
            if active:
                now = wp.where(delta > zero, 1, 0)
                if touch == 1 and now == 0:
                    collisions = collisions + f64(1.0)
                    last_sep = t
                touch = now
        return d0, force

    return forces


def _lanes_sample(features: KernelFeatures):
    """``(record, pulls, finite)``: the sample from the lanes' terms summed in the one-thread
    kernel's order, the pulling-force test and the non-finite test, decided for the whole block."""
    real, vec_h, vec_c, (S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE) = _lanes_types(features)
    f64 = wp.float64
    _, write_sample = make_sample_recorder(features)
    sphere_terms, _, sums_add = make_sample_terms(features)
    NEED_SUMS = any(sample_needs(features))
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles
    S_OV = "max_overlap" in features.series
    S_COLL = "collisions" in features.series

    @wp.func
    def record(c: int, lane: int, col: int, t_j: f64, n: int, s: S, ov: OV, vel: VEL, force: FORCE, hist: HIST, touch: TOUCH,
               vel_below: BELOW, force_above: ABOVE, d0: real, f0: real, yf: real, inv_m: real, g: real, half_dt: real, d: real,
               d64: f64, m64: f64, start: f64, law_p: int, law_f: int, coef_p: vec_c, coef_f: vec_c, ov_max: f64, collisions: f64,
               collisions_before: f64, w_floor: f64, scratch: wp.array3d(dtype=f64), series: wp.array3d(dtype=f64),
               acc: wp.array2d(dtype=f64)):
        y_bottom, y_top, sum_y, sum_v, sum_v2, elastic, shifted = sums_start()
        block_sync()
        if wp.static(NEED_SUMS):
            gap, vs, el = sphere_terms(lane, real(s), real(ov), real(vel), real(force), real(force_above), vec_h(hist), d0, inv_m, g, half_dt, d, law_p, law_f, coef_p, coef_f)
            terms = wp.tile(wp.vec3d(gap, vs, el), preserve_type=True)
            for i in range(wp.static(NMAX)):
                if wp.static(UNIFORM) or i < n:
                    term = wp.tile_extract(terms, i)
                    y_bottom, y_top, sum_y, sum_v, sum_v2, elastic, shifted = sums_add(i, y_bottom, y_top, sum_y, sum_v, sum_v2, elastic,
                                                                                       shifted, term[0], term[1], term[2])
        ov_column = ov_max
        if wp.static(S_OV):
            ov_column = wp.tile_extract(wp.tile_max(wp.tile(ov_max)), 0)
        collisions_column = collisions_before
        if wp.static(S_COLL):
            collisions_column = collisions_before + wp.tile_extract(wp.tile_sum(wp.tile(collisions)), 0)
        if lane == 0:
            write_sample(c, col, t_j, n, y_bottom, y_top, sum_y, sum_v, sum_v2, elastic, shifted, f64(f0), f64(yf), d64, f64(g),
                         m64, start, ov_column, collisions_column, f64(0.0), f64(0.0), series, acc)

    @wp.func
    def pulls(lane: int, n: int, force: FORCE, repulsive_p: int, repulsive_f: int):
        repulsive = repulsive_p
        if lane == 0:
            repulsive = repulsive_f
        pull = int(0)
        if lane < n and repulsive == 1 and force < real(0.0):
            pull = 1
        block_sync()
        return wp.tile_extract(wp.tile_max(wp.tile(pull)), 0)

    @wp.func
    def finite(c: int, lane: int, n: int, s: S, ov: OV, vel: VEL, scratch: wp.array3d(dtype=f64)):
        # the one-thread kernel's sum s + Σ(v_i + δ_i), formed in its order by every lane
        block_sync()
        values = wp.tile(wp.vec3d(f64(s), f64(vel), f64(ov)), preserve_type=True)
        check = wp.tile_extract(values, 0)[0]
        for i in range(wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                value = wp.tile_extract(values, i)
                check = check + value[1] + value[2]
        return finite_flag(check)

    return record, pulls, finite


def _lanes_motion(features: KernelFeatures):
    """``(kick, drift, heights_before, heights_after)``: v += F dt/m − g dt in every lane, then
    contact i drifted with the new velocity of lane i−1, and the Poincaré heights around it."""
    real, vec_h, vec_c, (S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE) = _lanes_types(features)
    f64 = wp.float64
    velocity_kick = make_velocity_kick(features.gravity)
    _, height_add, _ = make_sample_terms(features)
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles

    @wp.func
    def kick(lane: int, n: int, vel: VEL, force: FORCE, force_above: ABOVE, vf: real, f0: real, kick_per_force: real, gravity_kick: real,
             dt: f64, w_floor: wp.ref[f64], p_max: wp.ref[f64], p_v2: wp.ref[f64]):
        if lane < n:
            vel = vel + velocity_kick(force, force_above, kick_per_force, gravity_kick)

    @wp.func
    def drift(lane: int, n: int, s: S, ov: OV, vel: VEL, vel_below: BELOW, dtr: real):
        block_sync()
        vel_below = wp.tile_extract(wp.tile(real(vel)), wp.max(lane - 1, 0))
        if lane == 0:
            s = s + vel * dtr
        elif lane < n:
            ov = ov - (vel - vel_below) * dtr

    @wp.func
    def column_heights(lane: int, n: int, s: real, ov: real, d: real):
        """Mass center ȳ [m] and y_N − y_1 [m] of the column, every lane summing the gaps in order."""
        gap = f64(d - ov)
        if lane == 0:
            gap = f64(s) + f64(0.5) * f64(d)
        block_sync()
        gaps = wp.tile(gap)
        y_bottom = f64(0.0)
        y_top = f64(0.0)
        sum_y = f64(0.0)
        for i in range(wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                y_bottom, y_top, sum_y = height_add(i, y_bottom, y_top, sum_y, wp.tile_extract(gaps, i))
        return sum_y / f64(n), y_top - y_bottom

    @wp.func
    def heights_before(c: int, lane: int, n: int, s: S, ov: OV, d: real, d64: f64, scratch: wp.array3d(dtype=f64)):
        return column_heights(lane, n, s, ov, d)

    @wp.func
    def heights_after(c: int, lane: int, n: int, s: S, ov: OV, d: real, d64: f64, scratch: wp.array3d(dtype=f64), mc_before: f64,
                      dil_before: f64):
        mc_after, dil_after = column_heights(lane, n, s, ov, d)
        return mc_before, dil_before, mc_after, dil_after

    return kick, drift, heights_before, heights_after


def _no_wave(features: KernelFeatures):
    """The wave hook of a layout that carries no wave arrival (never compiled: ``auto`` never
    gives it a wave study)."""
    real, vec_h, vec_c, (S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE) = _lanes_types(features)
    f64 = wp.float64

    @wp.func
    def wave(c: int, lane: int, n: int, t: f64, force: FORCE, vel: VEL, threshold: f64, front_velocity: f64,
             particle_acc: wp.array3d(dtype=f64), held: int):
        pass

    return wave


@functools.cache
def lanes_layout(features: KernelFeatures) -> Layout:
    """The lanes layout's hooks for the skeleton's loop."""
    record, pulls, finite = _lanes_sample(features)
    kick, drift, heights_before, heights_after = _lanes_motion(features)
    column_max, broadcast, reduce = make_block_reductions(features)
    return Layout(block=True, state_types=_lanes_types(features)[3], forces=_lanes_forces(features), wave=_no_wave(features),
                  record=record, pulls=pulls, column_max=column_max, broadcast=broadcast, kick=kick, heights_before=heights_before,
                  drift=drift, heights_after=heights_after, finite=finite, reduce=reduce)


@functools.cache
def make_lanes_kernel(features: KernelFeatures):
    """Build (once per feature set) the lanes kernel; launch it with ``block_dim = lanes_width(N_max)``."""
    if (reason := lanes_unsupported(features)) is not None:
        raise ValueError(f"the lanes kernel does not support {reason}")
    real = real_type(features.precision)
    f64 = wp.float64
    Params, State, vec_h, _ = make_structs(features.precision, features.history_size, features.coefficient_count)
    column_start = make_column_start(features)
    advance = make_advance(features, lanes_layout(features))
    NMAX = features.particle_max
    COLLISIONS = "collisions" in features.steps

    @wp.kernel(module="unique", enable_backward=False, module_options={"max_unroll": NMAX + 1})
    def advance_columns_lanes(params: Params, state: State, sample_begin: int, sample_end: int, sample_last: int, interval: f64,
                              poincare_phase: wp.array(dtype=f64), rest_window: f64,
                              # outputs
                              series: wp.array3d(dtype=f64), acc: wp.array2d(dtype=f64), poincare: wp.array3d(dtype=f64)):
        c, lane = wp.tid()
        n = params.particle_count[c]
        active = lane < n
        resting = column_start(c, lane, sample_begin, sample_end, series, acc)
        if resting < 0:
            return

        # the lane's sphere and contact; s is lane 0's (the others' copy goes stale)
        zero = real(0.0)
        s = state.bottom[c]
        ov = zero
        vel = zero
        hist = vec_h()
        touch = int(0)
        if active:
            ov = state.overlap[lane, c]
            vel = state.velocity[lane, c]
            hist = state.history[lane, c]
            if wp.static(COLLISIONS):
                touch = state.touching[lane, c]
        vel_below = wp.tile_extract(wp.tile(vel), wp.max(lane - 1, 0))
        force = zero
        force_above = zero

        # (no wave arrival and no scratch: series stands in for their arrays, never touched)
        advance(c, lane, n, resting, params, sample_begin, sample_end, sample_last, interval, zero, poincare_phase, rest_window,
                series, series, acc, series, poincare, s, ov, vel, force, hist, touch, vel_below, force_above, 0)

        if lane == 0:
            state.bottom[c] = s
        if active:
            state.overlap[lane, c] = ov
            state.velocity[lane, c] = vel
            state.history[lane, c] = hist
            if wp.static(COLLISIONS):
                state.touching[lane, c] = touch

    return advance_columns_lanes
