"""The cached kernel factory: one chunk kernel per :class:`~colsim.engine.kernels.features.KernelFeatures`.

One thread advances one column through a chunk of sample intervals; the time loop runs inside
the kernel, the host only launches chunks.  Each column steps with its own dt, which divides
the sample interval exactly.  Integration is Verlet leap-frog (kick–drift, velocities at half
steps, as the dissertation's code); sample-time velocities are synchronised with half a kick.

A column's state is copied into per-thread arrays for the whole chunk and written back once.
For columns of up to ``UNROLL_PARTICLES_MAX`` spheres every particle loop is unrolled at compile
time, so those arrays live in registers.  Everything a scene does not ask for is compiled out
with ``wp.static``: gravity, floor motion, each series, each accumulator and each kind of
per-step bookkeeping.  The floor's sine is advanced by a rotation per step and re-evaluated
exactly at every sample, so results do not depend on how the run is cut into chunks.

Kernel outputs: ``series[q, column, sample]`` (float64, q in ``features.series`` order),
``acc[slot, column]`` (float64, slots in ``features.accumulators`` order),
``particle_acc[k, particle, column]`` (wave data, k in :data:`PARTICLE_SLOTS` order) and
``poincare[column, sample, 2]`` (ȳ/d and Δ at the Poincaré instants).
"""

import functools
from typing import Any

import warp as wp

from .bookkeeping import FLAG_BITS_MAX, make_contact_flags, make_momentum_peak, make_overlap_peak
from .column_data import LocalState, local_state
from .features import KernelFeatures
from .funcs import make_law_dispatch, make_velocity_kick
from .sample import make_sample_recorder
from .skeleton import Layout, finite_flag, make_advance, make_column_start
from .status import PARTICLE_SLOTS
from .wave import WAVE_GATES, acc_type, make_wave_gates, make_wave_tracker
from .structs import make_structs, real_type

__all__ = ["make_chunk_kernel", "generated_source"]


def module_options(features: KernelFeatures) -> dict:
    """Warp module options of a feature set's kernel (unrolling depth)."""
    return {"max_unroll": features.particle_max + 1 if features.unrolled else 1}


def flag_bits(features: KernelFeatures) -> bool:
    """Whether the thread holds its touching flags as the bits of one int64 (bookkeeping.py):
    collisions counted in an unrolled column of at most FLAG_BITS_MAX contacts."""
    return "collisions" in features.steps and features.unrolled and features.particle_max <= FLAG_BITS_MAX


def wave_gated(features: KernelFeatures) -> bool:
    """Whether the wave update of each sphere sits behind gates the thread holds (wave.py): unrolled
    columns only (a long column's gates would take 56 bytes of stack per sphere)."""
    return "wave" in features.steps and features.unrolled


def thread_types(features: KernelFeatures) -> LocalState:
    """The per-thread state types of a feature set: the whole column in one thread (the touching
    flags one int64 where :func:`flag_bits`)."""
    types = local_state(features, features.particle_max, features.unrolled)
    if flag_bits(features):
        state = types.state
        types = types._replace(touch=wp.int64, state=(*state[:5], wp.ref[wp.int64], *state[6:]))
    return types


@functools.cache
def gate_matrix(features: KernelFeatures):
    """The Warp type of a column's wave gates: ``N_max × WAVE_GATES`` float64 (wave.py)."""
    return wp.types.matrix(shape=(features.particle_max, WAVE_GATES), dtype=wp.float64)


def wave_acc_particles(features: KernelFeatures) -> int | None:
    """Spheres of the thread's own copy of its column's wave accumulators where :func:`wave_gated`
    (the ``particles`` of :func:`.wave.acc_type`), None where the step updates the kernel's
    ``particle_acc``."""
    return features.particle_max if wave_gated(features) else None


def wave_acc_type(features: KernelFeatures):
    """The annotation of the wave accumulators the step updates: where :func:`wave_gated`, the
    thread's own copy of its column's (a fixed-size ``PARTICLE_SLOTS × N_max × 1`` float64 array,
    loaded at the start of a launch and stored at its end: an update then touches the thread's
    stack, not 12 rows of a global array a column apart); else the kernel's ``particle_acc``."""
    return acc_type(wave_acc_particles(features))


def held_type(features: KernelFeatures):
    """The annotation of what the thread holds across steps beyond the state (the layout's
    ``held``): a reference to its spheres' wave gates where :func:`wave_gated`, else an unused int."""
    if wave_gated(features):
        return wp.ref[gate_matrix(features)]
    return int


def _thread_bookkeeping(features: KernelFeatures):
    """``contact_steps(n, t, d0, ov, touch, ov_max, collisions, last_sep)``: the per-contact
    bookkeeping of one step in one thread — the overlap maximum [m] (a tree of maxima for unrolled
    columns, else a loop) and the separations (the int64 flag bits where :func:`flag_bits`, else a
    flag per contact), bookkeeping.py."""
    types = thread_types(features)
    real = types.real
    f64 = wp.float64
    S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE = types.state
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles
    OVERLAP = "overlap" in features.steps
    COLLISIONS = "collisions" in features.steps
    OVERLAP_TREE = OVERLAP and features.unrolled
    FLAG_BITS = flag_bits(features)
    # the tree has 2N − 1 functions: built only for the unrolled columns that use it (at N = 10⁵
    # building it took minutes of Python before anything compiled)
    overlap_peak = make_overlap_peak(features) if OVERLAP_TREE else None
    _, _, separations = make_contact_flags(features)

    @wp.func
    def contact_steps(n: int, t: f64, d0: real, ov: OV, touch: TOUCH, ov_max: wp.ref[f64], collisions: wp.ref[f64], last_sep: wp.ref[f64]):
        zero = real(0.0)
        if wp.static(OVERLAP_TREE):
            ov_max = f64(overlap_peak(n, real(ov_max), d0, ov))
        elif wp.static(OVERLAP):
            ov_max = wp.max(ov_max, f64(d0))
            for i in range(1, wp.static(NMAX)):
                if wp.static(UNIFORM) or i < n:
                    ov_max = wp.max(ov_max, f64(ov[i]))
        if wp.static(FLAG_BITS):
            parted, flags = separations(n, d0, ov, touch)
            touch = flags
            if parted > 0:
                collisions = collisions + f64(parted)
                last_sep = t
        elif wp.static(COLLISIONS):
            for i in range(wp.static(NMAX)):
                if wp.static(UNIFORM) or i < n:
                    delta = d0
                    if i > 0:
                        delta = ov[i]
                    now = wp.where(delta > zero, 1, 0)
                    if touch[i] == 1 and now == 0:
                        collisions = collisions + f64(1.0)
                        last_sep = t
                    touch[i] = now

    return contact_steps


def _thread_forces(features: KernelFeatures):
    """The step's contact forces, floor first, and the per-contact bookkeeping, in one thread."""
    types = thread_types(features)
    real, vec_c = types.real, types.vec_c
    f64 = wp.float64
    S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE = types.state
    HELD = held_type(features)
    law_force, _ = make_law_dispatch(features.laws)
    contact_steps = _thread_bookkeeping(features)
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles
    GRAVITY = features.gravity
    VERLET = features.integrator == "velocity_verlet"

    @wp.func
    def forces(lane: int, n: int, t: f64, yf: real, vf: real, s: S, ov: OV, vel: VEL, force: FORCE, hist: HIST, touch: TOUCH,
               vel_below: BELOW, force_above: ABOVE, inv_m: real, g: real, half_dt: real, law_p: int, law_f: int, coef_p: vec_c,
               coef_f: vec_c, ov_max: wp.ref[f64], collisions: wp.ref[f64], last_sep: wp.ref[f64], held: HELD):
        # ---- contact forces: floor (contact 0), then pairs i-1|i.  Overlap rates come from
        # the half-step velocities (leap-frog) or, with velocity Verlet, from velocities
        # predicted at t_n with the previous step's accelerations.  Each prediction is formed
        # just before its contact overwrites the force it reads, and only the one below is
        # carried: no per-sphere array of predictions (registers the GPU would spill)
        zero = real(0.0)
        d0 = yf - s
        rate0 = vf - vel[0]
        vp_below = zero
        if wp.static(VERLET):
            a_prev = (force[0] - force[1]) * inv_m
            if wp.static(GRAVITY):
                a_prev = a_prev - g
            vp_below = vel[0] + a_prev * half_dt
            rate0 = vf - vp_below
        f0, h0 = law_force(law_f, d0, rate0, hist[0], coef_f)
        force[0] = f0
        hist[0] = h0
        for i in range(1, wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                rate = vel[i - 1] - vel[i]
                if wp.static(VERLET):
                    a_prev = (force[i] - force[i + 1]) * inv_m
                    if wp.static(GRAVITY):
                        a_prev = a_prev - g
                    vp = vel[i] + a_prev * half_dt
                    rate = vp_below - vp
                    vp_below = vp
                fi, hi = law_force(law_p, ov[i], rate, hist[i], coef_p)
                force[i] = fi
                hist[i] = hi

        # ---- per-contact bookkeeping a scene asked for
        contact_steps(n, t, d0, ov, touch, ov_max, collisions, last_sep)
        return d0, f0

    return forces


def _thread_sample(features: KernelFeatures):
    """``(record, pulls, finite)``: the sample, the pulling-force test and the non-finite test, in one thread."""
    types = thread_types(features)
    real, vec_c = types.real, types.vec_c
    f64 = wp.float64
    S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE = types.state
    record_sample, _ = make_sample_recorder(features)
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles

    @wp.func
    def record(c: int, lane: int, col: int, t_j: f64, n: int, s: S, ov: OV, vel: VEL, force: FORCE, hist: HIST, touch: TOUCH,
               vel_below: BELOW, force_above: ABOVE, d0: real, f0: real, yf: real, inv_m: real, g: real, half_dt: real, d: real,
               d64: f64, m64: f64, start: f64, law_p: int, law_f: int, coef_p: vec_c, coef_f: vec_c, ov_max: f64, collisions: f64,
               collisions_before: f64, w_floor: f64, scratch: wp.array3d(dtype=f64), series: wp.array3d(dtype=f64),
               acc: wp.array2d(dtype=f64)):
        record_sample(c, col, t_j, n, s, ov, vel, force, hist, d0, yf, inv_m, g, half_dt, d, m64, start,
                      law_p, law_f, coef_p, coef_f, ov_max, collisions, w_floor, series, acc)

    @wp.func
    def pulls(lane: int, n: int, force: FORCE, repulsive_p: int, repulsive_f: int):
        zero = real(0.0)
        pull = int(0)
        if repulsive_f == 1 and force[0] < zero:
            pull = 1
        for i in range(1, wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                if repulsive_p == 1 and force[i] < zero:
                    pull = 1
        return pull

    @wp.func
    def finite(c: int, lane: int, n: int, s: S, ov: OV, vel: VEL, scratch: wp.array3d(dtype=f64)):
        check = f64(s)
        for i in range(wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                check = check + f64(vel[i]) + f64(ov[i])
        return finite_flag(check)

    return record, pulls, finite


def _thread_motion(features: KernelFeatures):
    """``(kick, drift)``: v += a dt for every sphere (and the floor's work and the momentum peak),
    then x += v dt in gap form, in one thread."""
    types = thread_types(features)
    real = types.real
    f64 = wp.float64
    S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE = types.state
    velocity_kick = make_velocity_kick(features.gravity)
    momentum_peak = make_momentum_peak(features)
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles
    ENERGY = "energy" in features.steps
    MOMENTUM = "momentum_peak" in features.steps

    @wp.func
    def kick(lane: int, n: int, vel: VEL, force: FORCE, force_above: ABOVE, vf: real, f0: real, kick_per_force: real, gravity_kick: real,
             dt: f64, w_floor: wp.ref[f64], p_max: wp.ref[f64], p_v2: wp.ref[f64]):
        for i in range(wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                vel[i] = vel[i] + velocity_kick(force[i], force[i + 1], kick_per_force, gravity_kick)
        if wp.static(ENERGY):
            # the floor's work; the contacts' work is a function of the state (sample.py)
            w_floor = w_floor + f64(f0) * f64(vf) * dt
        if wp.static(MOMENTUM):
            peak, peak_v2 = momentum_peak(n, vel, f0, kick_per_force, gravity_kick, f64(p_max), f64(p_v2))
            p_max = peak
            p_v2 = peak_v2

    @wp.func
    def drift(lane: int, n: int, s: S, ov: OV, vel: VEL, vel_below: BELOW, dtr: real):
        s = s + vel[0] * dtr
        for i in range(1, wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                ov[i] = ov[i] - (vel[i] - vel[i - 1]) * dtr

    return kick, drift


def _thread_column(features: KernelFeatures):
    """``(wave, heights_before, heights_after, column_max, broadcast, reduce)``: the wave tracker,
    the Poincaré heights, and the block reductions (none: one thread holds the column)."""
    types = thread_types(features)
    real = types.real
    f64 = wp.float64
    S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE = types.state
    track_wave = make_wave_tracker(features)
    _, _, wave_quiet, wave_update = make_wave_gates(wave_acc_particles(features))
    HELD = held_type(features)
    WAVE_ACC = wave_acc_type(features)
    WAVE_GATED = wave_gated(features)
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles

    @wp.func
    def wave(c: int, lane: int, n: int, t: f64, force: FORCE, vel: VEL, threshold: f64, front_velocity: f64,
             particle_acc: WAVE_ACC, held: HELD):
        if wp.static(WAVE_GATED):
            # per sphere: the update only where a value left its gate (wave.py); held: the gates,
            # particle_acc: the thread's own copy of its column's wave accumulators (column 0)
            for i in range(wp.static(NMAX)):
                if wp.static(UNIFORM) or i < n:
                    if wave_quiet(force[i], force[i + 1], vel[i], held[i]) == 0:
                        held[i] = wave_update(0, i, t, force[i], force[i + 1], vel[i], threshold, front_velocity, particle_acc)
        else:
            track_wave(c, n, t, force, vel, threshold, front_velocity, particle_acc)

    @wp.func
    def column_heights(n: int, s: real, ov: Any, d: real, d64: f64):
        """Mass center ȳ [m] and y_N − y_1 [m] of the column, from the bottom height and the gaps."""
        y = f64(s) + f64(0.5) * d64
        sum_y = y
        for i in range(1, wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                y = y + f64(d - ov[i])
                sum_y = sum_y + y
        return sum_y / f64(n), y - (f64(s) + f64(0.5) * d64)

    @wp.func
    def heights_before(c: int, lane: int, n: int, s: S, ov: OV, d: real, d64: f64, scratch: wp.array3d(dtype=f64)):
        return column_heights(n, s, ov, d, d64)

    @wp.func
    def heights_after(c: int, lane: int, n: int, s: S, ov: OV, d: real, d64: f64, scratch: wp.array3d(dtype=f64), mc_before: f64,
                      dil_before: f64):
        mc_after, dil_after = column_heights(n, s, ov, d, d64)
        return mc_before, dil_before, mc_after, dil_after

    @wp.func
    def column_max(x: f64):
        return x

    @wp.func
    def broadcast(x: int):
        return x

    @wp.func
    def reduce(ov_max: f64, collisions: f64, collisions_before: f64, last_sep: f64):
        return ov_max, collisions, last_sep

    return wave, heights_before, heights_after, column_max, broadcast, reduce


@functools.cache
def thread_layout(features: KernelFeatures) -> Layout:
    """The one-thread-per-column layout's hooks for the skeleton's loop."""
    forces = _thread_forces(features)
    record, pulls, finite = _thread_sample(features)
    kick, drift = _thread_motion(features)
    wave, heights_before, heights_after, column_max, broadcast, reduce = _thread_column(features)
    return Layout(block=False, state_types=thread_types(features).state, forces=forces, wave=wave, record=record, pulls=pulls,
                  column_max=column_max, broadcast=broadcast, kick=kick, heights_before=heights_before, drift=drift,
                  heights_after=heights_after, finite=finite, reduce=reduce, held_type=held_type(features), wave_type=wave_acc_type(features))


def _held_loaders(features: KernelFeatures):
    """``(load_held, store_held)``: what the thread holds across steps beyond the state, and
    gives back at the end of a launch.  Where :func:`wave_gated`: ``load_held(c, n, threshold,
    params, particle_acc, wave_acc)`` copies the column's wave accumulators into the thread's own
    ``wave_acc`` (:func:`wave_acc_type`) and returns its spheres' wave gates formed from them
    (wave.py); ``store_held(c, n, particle_acc, wave_acc)`` copies the accumulators back.  Else
    they do nothing (the held value is an unused 0)."""
    f64 = wp.float64
    Params, _, _, _ = make_structs(features.precision, features.history_size, features.coefficient_count)
    GateT = gate_matrix(features)
    _, wave_gate, _, _ = make_wave_gates(wave_acc_particles(features))
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles
    SLOTS = len(PARTICLE_SLOTS)
    WAVE_ACC = wave_acc_type(features)

    if not wave_gated(features):
        @wp.func
        def no_load(c: int, n: int, threshold: f64, params: Params, particle_acc: wp.array3d(dtype=f64), wave_acc: WAVE_ACC):
            return int(0)

        @wp.func
        def no_store(c: int, n: int, particle_acc: wp.array3d(dtype=f64), wave_acc: WAVE_ACC):
            pass

        return no_load, no_store

    @wp.func
    def load_held(c: int, n: int, threshold: f64, params: Params, particle_acc: wp.array3d(dtype=f64), wave_acc: WAVE_ACC):
        gates = GateT()
        for i in range(wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                for k in range(wp.static(SLOTS)):
                    wave_acc[k, i, 0] = particle_acc[k, i, c]
                gates[i] = wave_gate(0, i, threshold, params.front_velocity[c], wave_acc)
        return gates

    @wp.func
    def store_held(c: int, n: int, particle_acc: wp.array3d(dtype=f64), wave_acc: WAVE_ACC):
        for i in range(wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                for k in range(wp.static(SLOTS)):
                    particle_acc[k, i, c] = wave_acc[k, i, 0]

    return load_held, store_held


def _state_copies(features: KernelFeatures):
    """``(state_load, state_store)``: a column's state between the global :class:`State` and the
    thread's copies (registers when the loops are unrolled) — overlaps, velocities, histories, the
    per-contact touching flags (not the int64 bits of :func:`flag_bits`) and, for velocity Verlet,
    the forces."""
    _, State, _, _ = make_structs(features.precision, features.history_size, features.coefficient_count)
    S, OV, VEL, FORCE, HIST, TOUCH, BELOW, ABOVE = thread_types(features).state
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles
    FLAGS = "collisions" in features.steps and not flag_bits(features)
    VERLET = features.integrator == "velocity_verlet"

    @wp.func
    def state_load(state: State, c: int, n: int, ov: OV, vel: VEL, force: FORCE, hist: HIST, touch: TOUCH):
        for i in range(wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                ov[i] = state.overlap[i, c]
                vel[i] = state.velocity[i, c]
                hist[i] = state.history[i, c]
                if wp.static(FLAGS):
                    touch[i] = state.touching[i, c]
                if wp.static(VERLET):
                    force[i] = state.force[i, c]

    @wp.func
    def state_store(state: State, c: int, n: int, ov: OV, vel: VEL, force: FORCE, hist: HIST, touch: TOUCH):
        for i in range(wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                state.overlap[i, c] = ov[i]
                state.velocity[i, c] = vel[i]
                state.history[i, c] = hist[i]
                if wp.static(FLAGS):
                    state.touching[i, c] = touch[i]
                if wp.static(VERLET):
                    state.force[i, c] = force[i]

    return state_load, state_store


@functools.cache
def make_chunk_kernel(features: KernelFeatures):
    """Build (once per feature set) the kernel that advances columns through sample intervals."""
    real = real_type(features.precision)
    f64 = wp.float64
    Params, State, vec_h, _ = make_structs(features.precision, features.history_size, features.coefficient_count)
    types = thread_types(features)
    OvT, VelT, ForceT, HistT, TouchT = types.ov, types.vel, types.force, types.hist, types.touch
    column_start = make_column_start(features)
    advance = make_advance(features, thread_layout(features))
    flags_load, flags_store, _ = make_contact_flags(features)
    load_held, store_held = _held_loaders(features)
    state_load, state_store = _state_copies(features)
    FLAG_BITS = flag_bits(features)
    NMAX = features.particle_max
    NMAX_PLUS = NMAX + 1
    UNROLLED = features.unrolled
    WAVE_GATED = wave_gated(features)
    WAVE_SLOTS = len(PARTICLE_SLOTS)

    @wp.kernel(module="unique", enable_backward=False, module_options=module_options(features))
    def advance_columns(params: Params, state: State, sample_begin: int, sample_end: int, sample_last: int, interval: f64,
                        wave_threshold: real, poincare_phase: wp.array(dtype=f64), rest_window: f64,
                        # outputs
                        series: wp.array3d(dtype=f64), acc: wp.array2d(dtype=f64), particle_acc: wp.array3d(dtype=f64),
                        poincare: wp.array3d(dtype=f64)):
        c = wp.tid()
        n = params.particle_count[c]
        resting = column_start(c, 0, sample_begin, sample_end, series, acc)
        if resting < 0:
            return

        # per-thread copies of the state (registers when the loops are unrolled)
        s = state.bottom[c]
        if wp.static(UNROLLED):
            ov = OvT()
            vel = VelT()
            force = ForceT()
            hist = HistT()
        else:
            ov = wp.zeros(shape=NMAX, dtype=real)
            vel = wp.zeros(shape=NMAX, dtype=real)
            force = wp.zeros(shape=NMAX_PLUS, dtype=real)
            hist = wp.zeros(shape=NMAX, dtype=vec_h)
        # the touching flags: bits of one int64 (bookkeeping.py) or one flag per contact
        if wp.static(FLAG_BITS):
            touch = flags_load(state.touching, c, n)
        elif wp.static(UNROLLED):
            touch = TouchT()
        else:
            touch = wp.zeros(shape=NMAX, dtype=wp.int32)
        # a gated column's wave accumulators: the thread's own copy for the launch, and its gates
        if wp.static(WAVE_GATED):
            wave_acc = wp.zeros(shape=(WAVE_SLOTS, NMAX, 1), dtype=f64)
        else:
            wave_acc = particle_acc
        held = load_held(c, n, f64(wave_threshold), params, particle_acc, wave_acc)
        state_load(state, c, n, ov, vel, force, hist, touch)
        vel_below = real(0.0)
        force_above = real(0.0)

        advance(c, 0, n, resting, params, sample_begin, sample_end, sample_last, interval, wave_threshold, poincare_phase, rest_window,
                series, series, acc, wave_acc, poincare, s, ov, vel, force, hist, touch, vel_below, force_above, held)

        state.bottom[c] = s
        state_store(state, c, n, ov, vel, force, hist, touch)
        if wp.static(FLAG_BITS):
            flags_store(state.touching, c, n, touch)
        store_held(c, n, particle_acc, wave_acc)

    return advance_columns


def generated_source(features: KernelFeatures, device: str = "cpu") -> str:
    """The C++/CUDA source Warp generates for a feature set (to inspect what is compiled in)."""
    from warp._src.context import ModuleBuilder

    module = make_chunk_kernel(features).module
    block_dim = 1 if device == "cpu" else 256
    options = module.resolve_options(wp.config, block_dim=block_dim) | {"output_arch": None, "block_dim": block_dim}
    return ModuleBuilder(module, options).codegen("cpu" if device == "cpu" else "cuda")
