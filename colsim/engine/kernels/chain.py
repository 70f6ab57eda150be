"""The chain kernel: one long column per block of threads, several spheres per thread.

For columns longer than the lanes kernel holds (a wave study on a chain of 10⁴ beads, a few tens
of columns of 10³ spheres), :func:`make_chain_kernel` builds a kernel launched with
``wp.launch_tiled(kernel, dim=[column_count], block_dim=B)`` where ``(B, P) = chain_shape(N_max)``:
thread ``t`` holds the P consecutive spheres ``t·P … t·P + P − 1`` (their velocities, the overlaps
and histories of the contacts below them, touching flags) in registers (or, for P >
:data:`CHAIN_UNROLL_MAX`, in per-thread arrays).  Sphere 0's contact is the floor, its overlap
``y_floor − s`` with the bottom height s held by thread 0.

Each step costs two exchanges of one value per thread through a block-wide tile, as the lanes
kernel's: the force of the contact above a thread's last sphere (the next thread's first
contact), and after the kick the new velocity of the sphere below a thread's first sphere (the
previous thread's last sphere), which drifts the first contact and gives the next step's overlap
rate.  Within a thread the spheres are stepped in order with the one-thread kernel's
floating-point operations, so the state is bitwise that of :mod:`colsim.engine.kernels.thread`.

Sums over the whole column (the sample series, the Poincaré heights, the per-sphere positions
of ``record.spheres`` and the non-finite test) must be formed sphere by sphere in the one-thread
kernel's order to stay bitwise equal.  Every thread writes its spheres' terms to a per-column
scratch array in global memory (``scratch[row, sphere, column]``), the block synchronises, and
thread 0 sums them in order — N dependent additions per sample, against the N/B-fold shorter
steps in between.  Maxima and counts are reduced with ``wp.tile_max``/``wp.tile_sum``, exact for
them.  Control flow stays uniform over a block: every decision to stop is broadcast through a
tile.

The kernel carries leap-frog, every law and floor, overlap maxima, collisions, floor-force
peaks, wave arrival, per-sphere series, Poincaré samples, stop-at-rest and both freezes.
Velocity Verlet, energy work and the momentum peak make :func:`chain_unsupported` name them, and
:func:`colsim.engine.launch.choose_kernel` then keeps the one-thread kernel.
"""

import functools

import warp as wp

from ...diagnostics import SPHERE_SERIES, series_base
from .column_data import LocalState, local_state
from .features import KernelFeatures
from .funcs import make_law_dispatch, make_velocity_kick
from .sample import make_sample_recorder, make_sample_terms, sample_needs, sums_start
from .skeleton import Layout, block_sync, finite_flag, make_advance, make_block_reductions, make_column_start
from .structs import make_structs, real_type
from .wave import make_sphere_wave_tracker

__all__ = ["make_chain_kernel", "chain_shape", "chain_unsupported", "chain_sphere_probes", "CHAIN_THREADS", "CHAIN_UNROLL_MAX",
           "CHAIN_STEPS", "SCRATCH_ROWS"]

CHAIN_THREADS = 256
"""Most threads per column block [-]; a column of N spheres gets P = ⌈N / CHAIN_THREADS⌉ spheres per
thread.  (Chosen from bench/gpu_shapes.py on an H100; 128–1024 are all valid.)"""

CHAIN_UNROLL_MAX = 16
"""Up to this many spheres per thread the per-thread loops are unrolled (state in registers)."""

CHAIN_STEPS = frozenset({"overlap", "collisions", "floor_peak", "wave"})
"""Per-step bookkeeping the chain kernel carries (see :data:`colsim.engine.kernels.features.STEP_FEATURES`)."""

SCRATCH_ROWS = ("gap", "velocity", "elastic", "resultant", "check_velocity", "check_overlap", "height_before", "height_after")
"""Rows of the per-column scratch array: the per-sphere terms the block's thread 0 sums in order."""
R_GAP, R_VEL, R_EL, R_RES, R_CHK_V, R_CHK_OV, R_H_BEFORE, R_H_AFTER = range(len(SCRATCH_ROWS))


def chain_shape(particle_max: int, threads: int | None = None) -> tuple[int, int]:
    """``(block_dim, spheres_per_thread)`` of a chain of up to ``particle_max`` spheres: P =
    ⌈N / threads⌉ (``threads`` defaults to :data:`CHAIN_THREADS`), B the smallest multiple of the
    32-thread warp that holds N spheres at P per thread."""
    threads = threads or CHAIN_THREADS
    per_thread = max(1, -(-particle_max // threads))
    used = -(-particle_max // per_thread)
    return 32 * max(1, -(-used // 32)), per_thread


def chain_unsupported(features: KernelFeatures) -> str | None:
    """Why a feature set cannot run on the chain kernel, or None when it can."""
    if features.integrator != "leapfrog":
        return f"integrator {features.integrator}"
    extra = sorted(features.steps - CHAIN_STEPS)
    if extra:
        return "per-step " + ", ".join(extra)
    return None


def chain_sphere_probes(features: KernelFeatures) -> tuple[tuple[int, int, int, int], ...]:
    """``(sphere index (0-based), position row, velocity row, force row)`` of every sphere whose
    series the scene records (rows into ``features.series``, −1 when not recorded)."""
    spheres = sorted({int(name.rpartition("_")[2]) for name in features.series if series_base(name) in SPHERE_SERIES})
    rows = []
    for k in spheres:
        rows.append((k - 1,) + tuple(features.series.index(f"{base}_{k}") if f"{base}_{k}" in features.series else -1 for base in SPHERE_SERIES))
    return tuple(rows)


def _probe_chain(probes, features: KernelFeatures):
    """Thread 0's writer of the per-sphere series from the scratch rows (one link per sphere)."""
    link = None
    for i, row_y, row_v, row_f in reversed(probes):
        link = _probe_link(i, row_y, row_v, row_f, link)
    return link


def _probe_link(i: int, ROW_Y: int, ROW_V: int, ROW_F: int, rest):
    f64 = wp.float64

    def probe(c: int, col: int, scratch: wp.array3d(dtype=f64), series: wp.array3d(dtype=f64)):
        if wp.static(ROW_Y >= 0):
            # the one-thread probe's y = s + d/2 + Σ_{j=1..i} (d − δ_j), term by term in order
            y = scratch[wp.static(R_GAP), 0, c]
            for j in range(1, wp.static(i + 1)):
                y = y + scratch[wp.static(R_GAP), j, c]
            series[ROW_Y, c, col] = y
        if wp.static(ROW_V >= 0):
            series[ROW_V, c, col] = scratch[wp.static(R_VEL), wp.static(i), c]
        if wp.static(ROW_F >= 0):
            series[ROW_F, c, col] = scratch[wp.static(R_RES), wp.static(i), c]
        if wp.static(rest is not None):
            wp.static(rest)(c, col, scratch, series)

    tag = "_".join("x" if r < 0 else str(r) for r in (ROW_Y, ROW_V, ROW_F))
    return wp.func(probe, name=f"colsim_chain_probe_{i}_{tag}")


def chain_types(features: KernelFeatures, per_thread: int) -> LocalState:
    """The per-thread state types for P spheres per thread (registers for P ≤ :data:`CHAIN_UNROLL_MAX`)."""
    return local_state(features, per_thread, per_thread <= CHAIN_UNROLL_MAX)


def _chain_forces(features: KernelFeatures, P: int):
    """``(forces, wave)``: the thread's contacts (thread 0's first: the floor), each with the
    per-contact bookkeeping, then the force above its last sphere from the next thread; and the
    wave arrival of its spheres."""
    types = chain_types(features, P)
    real, vec_c = types.real, types.vec_c
    f64 = wp.float64
    S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE = types.state
    law_force, _ = make_law_dispatch(features.laws)
    track_sphere = make_sphere_wave_tracker()
    OVERLAP = "overlap" in features.steps
    COLLISIONS = "collisions" in features.steps

    @wp.func
    def contact_steps(delta: real, touch: int, t: f64, ov_max: f64, collisions: f64, last_sep: f64):
        """One contact's per-step bookkeeping: overlap maximum [m], touching flag, separations and
        the time of the last one [s]."""
        now = touch
        if wp.static(OVERLAP):
            ov_max = wp.max(ov_max, f64(delta))
        if wp.static(COLLISIONS):
            now = wp.where(delta > real(0.0), 1, 0)
            if touch == 1 and now == 0:
                collisions = collisions + f64(1.0)
                last_sep = t
        return ov_max, now, collisions, last_sep

    @wp.func
    def forces(lane: int, n: int, t: f64, yf: real, vf: real, s: S, ov: OV, vel: VEL, force: FORCE, hist: HIST, touch: TOUCH,
               vel_below: BELOW, force_above: ABOVE, inv_m: real, g: real, half_dt: real, law_p: int, law_f: int, coef_p: vec_c,
               coef_f: vec_c, ov_max: wp.ref[f64], collisions: wp.ref[f64], last_sep: wp.ref[f64], held: int):
        zero = real(0.0)
        base = lane * wp.static(P)
        block = wp.block_dim()
        d0 = yf - s
        f0 = zero
        if base < n:
            delta = ov[0]
            rate = vel_below - vel[0]
            law = law_p
            coef = coef_p
            if lane == 0:
                delta = d0
                rate = vf - vel[0]
                law = law_f
                coef = coef_f
            fk, hk = law_force(law, delta, rate, hist[0], coef)
            force[0] = fk
            hist[0] = hk
            ov_max, now, collisions, last_sep = contact_steps(delta, touch[0], t, ov_max, collisions, last_sep)
            touch[0] = now
        for k in range(1, wp.static(P)):
            if base + k < n:
                fk, hk = law_force(law_p, ov[k], vel[k - 1] - vel[k], hist[k], coef_p)
                force[k] = fk
                hist[k] = hk
                ov_max, now, collisions, last_sep = contact_steps(ov[k], touch[k], t, ov_max, collisions, last_sep)
                touch[k] = now
        if lane == 0:
            f0 = force[0]
        block_sync()
        force_next = wp.tile_extract(wp.tile(real(force[0])), wp.min(lane + 1, block - 1))
        if base + wp.static(P) >= n:
            force_next = zero
        force[wp.static(P)] = force_next
        return d0, f0

    @wp.func
    def wave(c: int, lane: int, n: int, t: f64, force: FORCE, vel: VEL, threshold: f64, front_velocity: f64,
             particle_acc: wp.array3d(dtype=f64), held: int):
        base = lane * wp.static(P)
        for k in range(wp.static(P)):
            if base + k < n:
                track_sphere(c, base + k, t, force[k], force[k + 1], vel[k], threshold, front_velocity, particle_acc)

    return forces, wave


def _chain_sample(features: KernelFeatures, P: int):
    """``(record, pulls)``: the sample — every thread's sphere terms into the scratch rows, thread
    0 summing them in the one-thread kernel's order — and the pulling-force test of the block."""
    types = chain_types(features, P)
    real, vec_c = types.real, types.vec_c
    f64 = wp.float64
    S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE = types.state
    _, write_sample = make_sample_recorder(features)
    sphere_terms, _, sums_add = make_sample_terms(features)
    NEED_SUMS = any(sample_needs(features))
    PROBES = chain_sphere_probes(features)
    probe_chain = _probe_chain(PROBES, features) if PROBES else None
    NEED_PROBE_Y = any(p[1] >= 0 for p in PROBES)
    NEED_PROBE_VF = any(p[2] >= 0 or p[3] >= 0 for p in PROBES)
    NEED_SCRATCH_SAMPLE = NEED_SUMS or bool(PROBES)
    GRAVITY = features.gravity

    @wp.func
    def record(c: int, lane: int, col: int, t_j: f64, n: int, s: S, ov: OV, vel: VEL, force: FORCE, hist: HIST, touch: TOUCH,
               vel_below: BELOW, force_above: ABOVE, d0: real, f0: real, yf: real, inv_m: real, g: real, half_dt: real, d: real,
               d64: f64, m64: f64, start: f64, law_p: int, law_f: int, coef_p: vec_c, coef_f: vec_c, ov_max: f64, collisions: f64,
               collisions_before: f64, w_floor: f64, scratch: wp.array3d(dtype=f64), series: wp.array3d(dtype=f64),
               acc: wp.array2d(dtype=f64)):
        base = lane * wp.static(P)
        if wp.static(NEED_SCRATCH_SAMPLE):
            for k in range(wp.static(P)):
                i = base + k
                if i < n:
                    gap, vs, el = sphere_terms(i, s, ov[k], vel[k], force[k], force[k + 1], hist[k], d0, inv_m, g, half_dt, d,
                                               law_p, law_f, coef_p, coef_f)
                    if wp.static(NEED_PROBE_Y):
                        gap = f64(d - ov[k])
                        if i == 0:
                            gap = f64(s) + f64(0.5) * f64(d)
                    if wp.static(NEED_PROBE_VF):
                        resultant = force[k] - force[k + 1]
                        a = resultant * inv_m
                        if wp.static(GRAVITY):
                            a = a - g
                        vs = f64(vel[k] + a * half_dt)
                        scratch[R_RES, i, c] = f64(resultant)
                    scratch[R_GAP, i, c] = gap
                    scratch[R_VEL, i, c] = vs
                    scratch[R_EL, i, c] = el
        y_bottom, y_top, sum_y, sum_v, sum_v2, elastic, shifted = sums_start()
        # (the reductions below synchronise the block after the scratch writes)
        block_sync()
        ov_column = wp.tile_extract(wp.tile_max(wp.tile(ov_max)), 0)
        collisions_column = collisions_before + wp.tile_extract(wp.tile_sum(wp.tile(collisions)), 0)
        if lane == 0:
            if wp.static(NEED_SUMS):
                for i in range(n):
                    y_bottom, y_top, sum_y, sum_v, sum_v2, elastic, shifted = sums_add(i, y_bottom, y_top, sum_y, sum_v, sum_v2, elastic,
                                                                                       shifted, scratch[R_GAP, i, c], scratch[R_VEL, i, c], scratch[R_EL, i, c])
            write_sample(c, col, t_j, n, y_bottom, y_top, sum_y, sum_v, sum_v2, elastic, shifted, f64(f0), f64(yf), d64, f64(g),
                         m64, start, ov_column, collisions_column, f64(0.0), f64(0.0), series, acc)
            if wp.static(probe_chain is not None):
                wp.static(probe_chain)(c, col, scratch, series)
        # thread 0 has read the scratch rows before any thread writes them again
        block_sync()

    @wp.func
    def pulls(lane: int, n: int, force: FORCE, repulsive_p: int, repulsive_f: int):
        zero = real(0.0)
        base = lane * wp.static(P)
        pull = int(0)
        if base < n:
            repulsive = repulsive_p
            if lane == 0:
                repulsive = repulsive_f
            if repulsive == 1 and force[0] < zero:
                pull = 1
        for k in range(1, wp.static(P)):
            if base + k < n:
                if repulsive_p == 1 and force[k] < zero:
                    pull = 1
        block_sync()
        return wp.tile_extract(wp.tile_max(wp.tile(pull)), 0)

    return record, pulls


def _chain_motion(features: KernelFeatures, P: int):
    """``(kick, drift, finite)``: every sphere kicked, its contact drifted with the new velocity
    below it (the previous thread's last sphere for the first), and the non-finite test summed by
    thread 0 in the one-thread kernel's order."""
    types = chain_types(features, P)
    real = types.real
    f64 = wp.float64
    S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE = types.state
    velocity_kick = make_velocity_kick(features.gravity)

    @wp.func
    def kick(lane: int, n: int, vel: VEL, force: FORCE, force_above: ABOVE, vf: real, f0: real, kick_per_force: real, gravity_kick: real,
             dt: f64, w_floor: wp.ref[f64], p_max: wp.ref[f64], p_v2: wp.ref[f64]):
        base = lane * wp.static(P)
        for k in range(wp.static(P)):
            if base + k < n:
                vel[k] = vel[k] + velocity_kick(force[k], force[k + 1], kick_per_force, gravity_kick)

    @wp.func
    def drift(lane: int, n: int, s: S, ov: OV, vel: VEL, vel_below: BELOW, dtr: real):
        base = lane * wp.static(P)
        block_sync()
        vel_below = wp.tile_extract(wp.tile(real(vel[wp.static(P - 1)])), wp.max(lane - 1, 0))
        if base < n:
            if lane == 0:
                s = s + vel[0] * dtr
            else:
                ov[0] = ov[0] - (vel[0] - vel_below) * dtr
        for k in range(1, wp.static(P)):
            if base + k < n:
                ov[k] = ov[k] - (vel[k] - vel[k - 1]) * dtr

    @wp.func
    def finite(c: int, lane: int, n: int, s: S, ov: OV, vel: VEL, scratch: wp.array3d(dtype=f64)):
        # the one-thread kernel's sum s + Σ(v_i + δ_i), formed in its order by thread 0
        base = lane * wp.static(P)
        for k in range(wp.static(P)):
            if base + k < n:
                scratch[R_CHK_V, base + k, c] = f64(vel[k])
                scratch[R_CHK_OV, base + k, c] = f64(ov[k])
        block_sync()
        result = int(1)
        if lane == 0:
            check = f64(s)
            for i in range(n):
                check = check + scratch[R_CHK_V, i, c] + scratch[R_CHK_OV, i, c]
            result = finite_flag(check)
        block_sync()
        return wp.tile_extract(wp.tile(result), 0)

    return kick, drift, finite


def _chain_heights(features: KernelFeatures, P: int):
    """``(heights_before, heights_after)``: the Poincaré heights around a drift — every thread's
    gaps into a scratch row, thread 0 summing them in order."""
    types = chain_types(features, P)
    real = types.real
    f64 = wp.float64
    S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE = types.state
    _, height_add, _ = make_sample_terms(features)

    @wp.func
    def column_heights(lane: int, n: int, row: int, scratch: wp.array3d(dtype=f64), c: int):
        """Mass center ȳ [m] and y_N − y_1 [m] from the gaps in scratch row ``row`` (thread 0; the
        block has synchronised since they were written)."""
        y_bottom = f64(0.0)
        y_top = f64(0.0)
        sum_y = f64(0.0)
        if lane == 0:
            for i in range(n):
                y_bottom, y_top, sum_y = height_add(i, y_bottom, y_top, sum_y, scratch[row, i, c])
        return sum_y / f64(n), y_top - y_bottom

    @wp.func
    def store_gaps(c: int, lane: int, n: int, s: S, ov: OV, d: real, row: int, scratch: wp.array3d(dtype=f64)):
        base = lane * wp.static(P)
        for k in range(wp.static(P)):
            i = base + k
            if i < n:
                gap = f64(d - ov[k])
                if i == 0:
                    gap = f64(s) + f64(0.5) * f64(d)
                scratch[row, i, c] = gap

    @wp.func
    def heights_before(c: int, lane: int, n: int, s: S, ov: OV, d: real, d64: f64, scratch: wp.array3d(dtype=f64)):
        store_gaps(c, lane, n, s, ov, d, wp.static(R_H_BEFORE), scratch)
        return f64(0.0), f64(0.0)

    @wp.func
    def heights_after(c: int, lane: int, n: int, s: S, ov: OV, d: real, d64: f64, scratch: wp.array3d(dtype=f64), mc_before: f64,
                      dil_before: f64):
        store_gaps(c, lane, n, s, ov, d, wp.static(R_H_AFTER), scratch)
        block_sync()
        mc_before, dil_before = column_heights(lane, n, wp.static(R_H_BEFORE), scratch, c)
        mc_after, dil_after = column_heights(lane, n, wp.static(R_H_AFTER), scratch, c)
        # thread 0 has read the scratch rows before any thread writes them again
        block_sync()
        return mc_before, dil_before, mc_after, dil_after

    return heights_before, heights_after


@functools.cache
def chain_layout(features: KernelFeatures, per_thread: int) -> Layout:
    """The chain layout's hooks for the skeleton's loop (P = ``per_thread`` spheres per thread)."""
    forces, wave = _chain_forces(features, per_thread)
    record, pulls = _chain_sample(features, per_thread)
    kick, drift, finite = _chain_motion(features, per_thread)
    heights_before, heights_after = _chain_heights(features, per_thread)
    column_max, broadcast, reduce = make_block_reductions(features)
    return Layout(block=True, state_types=chain_types(features, per_thread).state, forces=forces, wave=wave, record=record, pulls=pulls,
                  column_max=column_max, broadcast=broadcast, kick=kick, heights_before=heights_before, drift=drift,
                  heights_after=heights_after, finite=finite, reduce=reduce)


@functools.cache
def make_chain_kernel(features: KernelFeatures, per_thread: int):
    """Build (once per feature set and P) the chain kernel; launch it with ``block_dim`` from
    :func:`chain_shape` and a scratch array ``[len(SCRATCH_ROWS), N_max, columns]`` of float64."""
    if (reason := chain_unsupported(features)) is not None:
        raise ValueError(f"the chain kernel does not support {reason}")
    real = real_type(features.precision)
    f64 = wp.float64
    Params, State, vec_h, _ = make_structs(features.precision, features.history_size, features.coefficient_count)
    types = chain_types(features, per_thread)
    OvT, VelT, ForceT, HistT, TouchT = types.ov, types.vel, types.force, types.hist, types.touch
    column_start = make_column_start(features)
    advance = make_advance(features, chain_layout(features, per_thread))
    P = per_thread
    P_PLUS = P + 1  # (a fixed-size array's shape must be a constant, not an expression)
    UNROLLED = P <= CHAIN_UNROLL_MAX
    COLLISIONS = "collisions" in features.steps

    @wp.kernel(module="unique", enable_backward=False, module_options={"max_unroll": (P + 1) if UNROLLED else 1})
    def advance_columns_chain(params: Params, state: State, sample_begin: int, sample_end: int, sample_last: int, interval: f64,
                              wave_threshold: real, poincare_phase: wp.array(dtype=f64), rest_window: f64, scratch: wp.array3d(dtype=f64),
                              # outputs
                              series: wp.array3d(dtype=f64), acc: wp.array2d(dtype=f64), particle_acc: wp.array3d(dtype=f64),
                              poincare: wp.array3d(dtype=f64)):
        c, lane = wp.tid()
        n = params.particle_count[c]
        base = lane * wp.static(P)
        resting = column_start(c, lane, sample_begin, sample_end, series, acc)
        if resting < 0:
            return

        # the thread's spheres base … base+P−1; s is thread 0's (the others' copy goes stale)
        s = state.bottom[c]
        if wp.static(UNROLLED):
            ov = OvT()
            vel = VelT()
            force = ForceT()
            hist = HistT()
            touch = TouchT()
        else:
            ov = wp.zeros(shape=P, dtype=real)
            vel = wp.zeros(shape=P, dtype=real)
            force = wp.zeros(shape=P_PLUS, dtype=real)
            hist = wp.zeros(shape=P, dtype=vec_h)
            touch = wp.zeros(shape=P, dtype=wp.int32)
        for k in range(wp.static(P)):
            if base + k < n:
                ov[k] = state.overlap[base + k, c]
                vel[k] = state.velocity[base + k, c]
                hist[k] = state.history[base + k, c]
                if wp.static(COLLISIONS):
                    touch[k] = state.touching[base + k, c]
        vel_below = wp.tile_extract(wp.tile(real(vel[wp.static(P - 1)])), wp.max(lane - 1, 0))
        force_above = real(0.0)  # (the chain keeps it in force[P])

        advance(c, lane, n, resting, params, sample_begin, sample_end, sample_last, interval, wave_threshold, poincare_phase, rest_window,
                scratch, series, acc, particle_acc, poincare, s, ov, vel, force, hist, touch, vel_below, force_above, 0)

        if lane == 0:
            state.bottom[c] = s
        for k in range(wp.static(P)):
            if base + k < n:
                state.overlap[base + k, c] = ov[k]
                state.velocity[base + k, c] = vel[k]
                state.history[base + k, c] = hist[k]
                if wp.static(COLLISIONS):
                    state.touching[base + k, c] = touch[k]

    return advance_columns_chain
