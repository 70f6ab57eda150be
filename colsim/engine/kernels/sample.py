"""The sample-time part of the chunk kernels: series values and sample-level accumulators.

Called once per sample interval per column (not per step), so its cost is small; it still only
contains the series and accumulators a scene requested.  A column's sums are formed from
per-sphere terms (:func:`make_sample_terms`) accumulated sphere by sphere in one fixed order,
whether one thread holds the whole column or each sphere sits in its own lane.
"""

import functools
from typing import Any

import warp as wp

from ...diagnostics import SPHERE_SERIES, STOPPING_THRESHOLD, series_base
from .features import KernelFeatures
from .funcs import make_law_dispatch

__all__ = ["make_sample_recorder", "make_sample_writer", "make_sample_terms", "make_contact_work", "sample_needs", "sums_start"]


def sample_needs(features: KernelFeatures) -> tuple[bool, bool, bool]:
    """Whether a feature set's samples need the heights, the velocities and the elastic energy."""
    names = features.series
    slots = features.accumulators
    y = {"mass_center", "potential_energy", "total_energy", "top_position", "bottom_position", "dilation", "free_space"}
    v = {"kinetic_energy", "total_energy", "fluctuating_velocity", "scaled_energy", "momentum"}
    y_slots = {"mc_max", "mc_rise_max", "free_space_max", "mc_count", "mech_start", "work_origin"}
    v_slots = {"ke_max", "scaled_max", "mech_start"}
    return (bool(y & set(names) or y_slots & set(slots)), bool(v & set(names) or v_slots & set(slots)),
            bool({"elastic_energy", "total_energy"} & set(names) or "elastic_start" in slots))


@wp.func
def sums_start():
    """The column sums of ``sums_add`` before the first sphere: bottom and top heights, Σy, Σv,
    Σv², the elastic energy and the shifted velocity sums, all zero."""
    zero = wp.float64(0.0)
    return zero, zero, zero, zero, zero, zero, wp.vec3d()


@functools.cache
def make_sample_terms(features: KernelFeatures):
    """``(sphere_terms, height_add, sums_add)``: the per-sphere terms of a column's sample sums
    and their accumulation, in the order every kernel uses.

    ``sphere_terms(i, s, ov_i, vel_i, force_i, force_above, hist_i, d0, inv_m, g, half_dt, d,
    law_p, law_f, coef_p, coef_f)`` gives sphere ``i``'s gap below it (``s + d/2`` for the lowest
    sphere) [m], its velocity synchronised to the sample time [m/s] and the elastic energy of
    contact ``i`` [J] (each 0 unless the samples need it).  ``sums_add`` adds sphere ``i``'s terms
    to the bottom and top heights [m], Σy [m], Σv [m/s], Σv² [m²/s²], elastic energy [J] and
    ``shifted`` = (v₀, Σ(v − v₀), Σ(v − v₀)²) [m/s, m/s, m²/s²], the velocities relative to the
    lowest sphere's (the fluctuating velocity only: Σv²/N − v̄² would cancel to its rounding
    where the spheres move almost together, and give √ε·|v| instead of 0 for N = 1);
    ``height_add`` is its height part alone.
    """
    f64 = wp.float64
    GRAVITY = features.gravity
    _, law_energy = make_law_dispatch(features.laws)
    NEED_Y, NEED_V, NEED_EL = sample_needs(features)
    NEED_SHIFTED = "fluctuating_velocity" in features.series

    @wp.func
    def sphere_terms(i: int, s: Any, ov_i: Any, vel_i: Any, force_i: Any, force_above: Any, hist_i: Any, d0: Any, inv_m: Any, g: Any,
                     half_dt: Any, d: Any, law_p: int, law_f: int, coef_p: Any, coef_f: Any):
        gap = f64(0.0)
        vs = f64(0.0)
        elastic = f64(0.0)
        if wp.static(NEED_Y):
            if i == 0:
                gap = f64(s) + f64(0.5) * f64(d)
            else:
                gap = f64(d - ov_i)
        if wp.static(NEED_V):
            a = (force_i - force_above) * inv_m
            if wp.static(GRAVITY):
                a = a - g
            vs = f64(vel_i + a * half_dt)
        if wp.static(NEED_EL):
            if i == 0:
                elastic = f64(law_energy(law_f, d0, hist_i, coef_f))
            else:
                elastic = f64(law_energy(law_p, ov_i, hist_i, coef_p))
        return gap, vs, elastic

    @wp.func
    def height_add(i: int, y_bottom: f64, y_top: f64, sum_y: f64, gap: f64):
        y = gap
        if i == 0:
            y_bottom = y
        else:
            y = y_top + gap
        return y_bottom, y, sum_y + y

    @wp.func
    def sums_add(i: int, y_bottom: f64, y_top: f64, sum_y: f64, sum_v: f64, sum_v2: f64, elastic: f64, shifted: wp.vec3d, gap: f64,
                 vs: f64, el: f64):
        if wp.static(NEED_Y):
            y_bottom, y_top, sum_y = height_add(i, y_bottom, y_top, sum_y, gap)
        if wp.static(NEED_V):
            sum_v = sum_v + vs
            sum_v2 = sum_v2 + vs * vs
        if wp.static(NEED_SHIFTED):
            if i == 0:
                shifted = wp.vec3d(vs, f64(0.0), f64(0.0))
            else:
                dv = vs - shifted[0]
                shifted = wp.vec3d(shifted[0], shifted[1] + dv, shifted[2] + dv * dv)
        if wp.static(NEED_EL):
            elastic = elastic + el
        return y_bottom, y_top, sum_y, sum_v, sum_v2, elastic, shifted

    return sphere_terms, height_add, sums_add


def make_sphere_probes(features: KernelFeatures):
    """A Warp function writing the per-sphere series (``sphere_position_<k>`` ...) of the spheres
    the scene chose, or None.  One link per sphere, its index a compile-time constant, so the
    per-thread state stays in registers."""
    spheres = sorted({int(name.rpartition("_")[2]) for name in features.series if series_base(name) in SPHERE_SERIES})
    probe = None
    for k in reversed(spheres):
        rows = tuple(features.series.index(f"{base}_{k}") if f"{base}_{k}" in features.series else -1 for base in SPHERE_SERIES)
        probe = _sphere_probe(k - 1, rows, probe, features)
    return probe


def _sphere_probe(i: int, rows: tuple[int, int, int], rest, features: KernelFeatures):
    f64 = wp.float64
    ROW_Y, ROW_V, ROW_F = rows
    GRAVITY = features.gravity

    def probe(c: int, col: int, s: Any, ov: Any, vel: Any, force: Any, inv_m: Any, g: Any, half_dt: Any, d: Any,
              series: wp.array3d(dtype=f64)):
        if wp.static(ROW_Y >= 0):
            y = f64(s) + f64(0.5) * f64(d)
            for j in range(1, wp.static(i + 1)):
                y = y + f64(d - ov[j])
            series[ROW_Y, c, col] = y
        resultant = force[wp.static(i)] - force[wp.static(i + 1)]
        if wp.static(ROW_V >= 0):
            a = resultant * inv_m
            if wp.static(GRAVITY):
                a = a - g
            series[ROW_V, c, col] = f64(vel[wp.static(i)] + a * half_dt)
        if wp.static(ROW_F >= 0):
            series[ROW_F, c, col] = f64(resultant)
        if wp.static(rest is not None):
            wp.static(rest)(c, col, s, ov, vel, force, inv_m, g, half_dt, d, series)

    rows_tag = "_".join("x" if r < 0 else str(r) for r in rows)  # a C++ identifier: no minus signs
    return wp.func(probe, name=f"colsim_sphere_probe_{i}_{rows_tag}_{'g' if GRAVITY else 'nog'}")


@functools.cache
def make_sample_writer(features: KernelFeatures):
    """``write_sample(c, col, t_j, n, y_bottom, y_top, sum_y, sum_v, sum_v2, elastic, shifted, f0,
    yf, d64, g64, m64, start, ov_max, collisions, w_floor, w_contact, series, acc)``: write sample
    ``col`` of column ``c`` from its sums (heights [m], Σv [m/s], Σv² [m²/s²], elastic energy [J],
    the shifted velocity sums of :func:`make_sample_terms`, floor force [N] and position [m], the
    works [J]) and update the sample accumulators — the one writer of every kernel layout."""
    f64 = wp.float64
    GRAVITY = features.gravity
    names = features.series

    def q(name: str) -> int:
        return names.index(name) if name in names else -1

    S_MC, S_KE, S_PE, S_EL, S_TOT = q("mass_center"), q("kinetic_energy"), q("potential_energy"), q("elastic_energy"), q("total_energy")
    S_FF, S_FP, S_TOP, S_BOT = q("floor_force"), q("floor_position"), q("top_position"), q("bottom_position")
    S_DIL, S_FREE, S_OV, S_COLL = q("dilation"), q("free_space"), q("max_overlap"), q("collisions")
    S_FLUCT, S_SCALED, S_MOM, S_WF, S_WC = q("fluctuating_velocity"), q("scaled_energy"), q("momentum"), q("floor_work"), q("contact_work")
    slot = features.slot
    A_KEMAX, A_KEABOVE, A_KELAST = slot("ke_max"), slot("ke_last_above"), slot("ke_last")
    A_MCMAX, A_MCTAP, A_RISE = slot("mc_max"), slot("mc_tap"), slot("mc_rise_max")
    A_FREE, A_SCALED = slot("free_space_max"), slot("scaled_max")
    A_MCN, A_MCMEAN, A_MCM2 = slot("mc_count"), slot("mc_mean"), slot("mc_m2")
    A_ELSTART, A_ELLAST, A_MSTART, A_MLAST = slot("elastic_start"), slot("elastic_last"), slot("mech_start"), slot("mech_last")
    THRESHOLD = STOPPING_THRESHOLD

    @wp.func
    def write_sample(c: int, col: int, t_j: f64, n: int, y_bottom: f64, y_top: f64, sum_y: f64, sum_v: f64, sum_v2: f64, elastic: f64,
                     shifted: wp.vec3d, f0: f64, yf: f64, d64: f64, g64: f64, m64: f64, start: f64, ov_max: f64, collisions: f64, w_floor: f64, w_contact: f64,
                     series: wp.array3d(dtype=f64), acc: wp.array2d(dtype=f64)):
        """Write sample ``col`` of column ``c`` from its sums and update the sample accumulators."""
        nf = f64(n)
        mc = sum_y / nf
        ke = f64(0.5) * m64 * sum_v2
        pe = m64 * g64 * sum_y
        free = (y_top - yf - (nf - f64(0.5)) * d64) / d64
        scaled = f64(0.0)
        if wp.static(GRAVITY):
            scaled = sum_v2 / (g64 * nf * nf * d64)
        if wp.static(S_MC >= 0):
            series[S_MC, c, col] = mc
        if wp.static(S_KE >= 0):
            series[S_KE, c, col] = ke
        if wp.static(S_PE >= 0):
            series[S_PE, c, col] = pe
        if wp.static(S_EL >= 0):
            series[S_EL, c, col] = elastic
        if wp.static(S_TOT >= 0):
            series[S_TOT, c, col] = ke + pe + elastic
        if wp.static(S_FF >= 0):
            series[S_FF, c, col] = f0
        if wp.static(S_FP >= 0):
            series[S_FP, c, col] = yf
        if wp.static(S_TOP >= 0):
            series[S_TOP, c, col] = y_top
        if wp.static(S_BOT >= 0):
            series[S_BOT, c, col] = y_bottom
        if wp.static(S_DIL >= 0):
            series[S_DIL, c, col] = (y_top - y_bottom) / d64
        if wp.static(S_FREE >= 0):
            series[S_FREE, c, col] = free
        if wp.static(S_OV >= 0):
            series[S_OV, c, col] = ov_max / d64
        if wp.static(S_COLL >= 0):
            series[S_COLL, c, col] = collisions
        if wp.static(S_FLUCT >= 0):
            mean_dv = shifted[1] / nf
            series[S_FLUCT, c, col] = wp.sqrt(wp.max(shifted[2] / nf - mean_dv * mean_dv, f64(0.0)))
        if wp.static(S_SCALED >= 0):
            series[S_SCALED, c, col] = scaled
        if wp.static(S_MOM >= 0):
            series[S_MOM, c, col] = m64 * sum_v
        if wp.static(S_WF >= 0):
            series[S_WF, c, col] = w_floor
        if wp.static(S_WC >= 0):
            series[S_WC, c, col] = w_contact
        if wp.static(A_KEMAX >= 0):
            ke_max = wp.max(acc[A_KEMAX, c], ke)
            acc[A_KEMAX, c] = ke_max
            if wp.static(A_KEABOVE >= 0):
                if ke > f64(THRESHOLD) * ke_max:
                    acc[A_KEABOVE, c] = t_j
            if wp.static(A_KELAST >= 0):
                acc[A_KELAST, c] = ke
        if wp.static(A_MCMAX >= 0):
            acc[A_MCMAX, c] = wp.max(acc[A_MCMAX, c], mc)
        if wp.static(A_RISE >= 0):
            if t_j >= start and not wp.isfinite(acc[A_MCTAP, c]):
                acc[A_MCTAP, c] = mc
            if wp.isfinite(acc[A_MCTAP, c]):
                acc[A_RISE, c] = wp.max(acc[A_RISE, c], (mc - acc[A_MCTAP, c]) / d64)
        if wp.static(A_FREE >= 0):
            acc[A_FREE, c] = wp.max(acc[A_FREE, c], free)
        if wp.static(A_SCALED >= 0):
            acc[A_SCALED, c] = wp.max(acc[A_SCALED, c], scaled)
        if wp.static(A_MCN >= 0):
            count = acc[A_MCN, c] + f64(1.0)
            x = mc / d64
            delta_mean = x - acc[A_MCMEAN, c]
            mean = acc[A_MCMEAN, c] + delta_mean / count
            acc[A_MCM2, c] = acc[A_MCM2, c] + delta_mean * (x - mean)
            acc[A_MCMEAN, c] = mean
            acc[A_MCN, c] = count
        if wp.static(A_ELSTART >= 0):
            if not wp.isfinite(acc[A_ELSTART, c]):
                acc[A_ELSTART, c] = elastic
            acc[A_ELLAST, c] = elastic
        if wp.static(A_MSTART >= 0):
            if not wp.isfinite(acc[A_MSTART, c]):
                acc[A_MSTART, c] = ke + pe
            acc[A_MLAST, c] = ke + pe

    return write_sample


@functools.cache
def make_sample_recorder(features: KernelFeatures):
    """``(record_sample, write_sample)``: Warp functions that write sample ``col`` of column ``c``
    and update its accumulators — from the column's arrays (one thread per column), or from sums
    a kernel formed another way (``write_sample``, :func:`make_sample_writer`).

    ``record_sample`` runs once per sample from inside the step loop; it is kept out of line
    (``inline=False``, its state passed by value) so that its code does not share the step's
    registers: inlined, the sample code made every step of the all-diagnostics kernel slower."""
    f64 = wp.float64
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles
    sphere_terms, _, sums_add = make_sample_terms(features)
    A_WO = features.slot("work_origin")
    record_spheres = make_sphere_probes(features)
    contact_work = make_contact_work(features)
    write_sample = make_sample_writer(features)

    @wp.func
    def column_sums(n: int, s: Any, ov: Any, vel: Any, force: Any, hist: Any, d0: Any, inv_m: Any, g: Any, half_dt: Any, d: Any,
                    law_p: int, law_f: int, coef_p: Any, coef_f: Any):
        """Bottom and top heights [m], Σy [m], Σv [m/s], Σv² [m²/s²] (velocities synchronised to
        the sample time), the elastic energy [J] and the shifted velocity sums (``sums_add``) of
        one column, summed over its spheres."""
        y_bottom, y_top, sum_y, sum_v, sum_v2, elastic, shifted = sums_start()
        for i in range(wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                gap, vs, el = sphere_terms(i, s, ov[i], vel[i], force[i], force[i + 1], hist[i], d0, inv_m, g, half_dt, d,
                                           law_p, law_f, coef_p, coef_f)
                y_bottom, y_top, sum_y, sum_v, sum_v2, elastic, shifted = sums_add(i, y_bottom, y_top, sum_y, sum_v, sum_v2, elastic,
                                                                                   shifted, gap, vs, el)
        return y_bottom, y_top, sum_y, sum_v, sum_v2, elastic, shifted

    @wp.func(inline=False)
    def record_sample(c: int, col: int, t_j: f64, n: int, s: Any, ov: Any, vel: Any, force: Any, hist: Any, d0: Any, yf: Any,
                      inv_m: Any, g: Any, half_dt: Any, d: Any, m64: f64, start: f64, law_p: int, law_f: int, coef_p: Any, coef_f: Any,
                      ov_max: f64, collisions: f64, w_floor: f64,
                      series: wp.array3d(dtype=f64), acc: wp.array2d(dtype=f64)):
        y_bottom, y_top, sum_y, sum_v, sum_v2, elastic, shifted = column_sums(n, s, ov, vel, force, hist, d0, inv_m, g, half_dt, d,
                                                                              law_p, law_f, coef_p, coef_f)
        w_contact = f64(0.0)
        if wp.static(A_WO >= 0):
            w_contact = contact_work(c, n, vel, sum_y, g, half_dt, m64, w_floor, acc)
        write_sample(c, col, t_j, n, y_bottom, y_top, sum_y, sum_v, sum_v2, elastic, shifted, f64(force[0]), f64(yf), f64(d), f64(g), m64, start,
                     ov_max, collisions, w_floor, w_contact, series, acc)
        if wp.static(record_spheres is not None):
            wp.static(record_spheres)(c, col, s, ov, vel, force, inv_m, g, half_dt, d, series)

    return record_sample, write_sample


@functools.cache
def make_contact_work(features: KernelFeatures):
    """``contact_work(c, n, vel, sum_y, g, half_dt, m64, w_floor, acc) -> W_c``: the work [J] the
    column's contacts have absorbed since the run began (elastic + dissipated), from the state at
    a sample; it also stores W_c in the ``contact_work`` accumulator.

    W_c = W_floor − E′ + E′(0) with E′ = ½mΣv² + mg(Σy − ½dt·Σv), v the step's own (half-step)
    velocities [m/s] and y the heights [m] (``sum_y``).  The contact work of one leap-frog step,
    dt·[F₀(v_floor − v̄₀) + Σᵢ Fᵢ(v̄ᵢ₋₁ − v̄ᵢ)] with v̄ a sphere's velocity at mid-kick, is, by
    the kick, F₀v_floor·dt − ΔE′ in exact arithmetic: summed over the steps it telescopes to the
    state function above (docs/physics.md §6), which costs nothing per step.  ``work_origin``
    keeps E′(0) − W_floor(0) + W_c(0), set at the first sample.
    """
    f64 = wp.float64
    NMAX = features.particle_max
    UNIFORM = features.uniform_particles
    GRAVITY = features.gravity
    A_WC, A_WO = features.slot("contact_work"), features.slot("work_origin")

    def contact_work(c: int, n: int, vel: Any, sum_y: f64, g: Any, half_dt: Any, m64: f64, w_floor: f64, acc: wp.array2d(dtype=f64)):
        sum_v = f64(0.0)
        sum_v2 = f64(0.0)
        for i in range(wp.static(NMAX)):
            if wp.static(UNIFORM) or i < n:
                v = f64(vel[i])
                sum_v = sum_v + v
                sum_v2 = sum_v2 + v * v
        energy = f64(0.5) * m64 * sum_v2
        if wp.static(GRAVITY):
            energy = energy + m64 * f64(g) * (sum_y - f64(half_dt) * sum_v)
        origin = acc[A_WO, c]
        if not wp.isfinite(origin):
            origin = energy - w_floor + acc[A_WC, c]
            acc[A_WO, c] = origin
        work = w_floor - energy + origin
        acc[A_WC, c] = work
        return work

    tag = f"{NMAX}_{'uniform' if UNIFORM else 'mixed'}_{features.precision}_{'g' if GRAVITY else 'nog'}_{A_WC}_{A_WO}"
    return wp.func(contact_work, name=f"colsim_contact_work_{tag}")
