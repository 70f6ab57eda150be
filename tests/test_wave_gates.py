"""The wave gates (colsim/engine/kernels/wave.py) against the ungated update they stand in front
of, bit for bit after every step, on value sequences chosen to break them: values exactly at the
arrival threshold, the front velocity, a peak or PULSE_DROP of a pulse's peak, a zero threshold,
NaN, ±inf and −0.

A gate may fire more often than the update needs, never less: where the gated run skips a step,
the update would have changed nothing.  The test runs both on the same sequence and compares every
accumulator of the sphere after every step.
"""

import numpy as np
import pytest
import warp as wp

from colsim.engine.kernels.status import PARTICLE_SLOTS
from colsim.engine.kernels.wave import PULSE_DROP, make_sphere_wave_tracker, make_wave_gates

SLOTS = len(PARTICLE_SLOTS)
STEPS = 400
COLUMNS = 48


def initial_accumulators(columns: int) -> np.ndarray:
    """The wave accumulators of one sphere per column as a run starts them (engine/state.py)."""
    acc = np.zeros((SLOTS, 1, columns))
    acc[[PARTICLE_SLOTS.index("arrival_time"), PARTICLE_SLOTS.index("front_time")]] = -1.0
    acc[PARTICLE_SLOTS.index("contact_force_peak")] = -np.inf
    return acc


def sequences(rng: np.random.Generator, real: type, thresholds: np.ndarray, fronts: np.ndarray):
    """Per column, STEPS values of the force below, the force above and the velocity, drawn from a
    small pool per column (so that values recur exactly: a peak is met again, a threshold is hit
    exactly) holding the column's threshold and front velocity, 1/PULSE_DROP and PULSE_DROP times
    pool values, zeros of both signs, and in some columns NaN and ±inf."""
    fb = np.empty((STEPS, COLUMNS), dtype=real)
    fa = np.empty((STEPS, COLUMNS), dtype=real)
    v = np.empty((STEPS, COLUMNS), dtype=real)
    for c in range(COLUMNS):
        base = rng.uniform(0.0, 2.0, 5) * max(thresholds[c], 1.0)
        pool = np.concatenate([base, base * PULSE_DROP, base / PULSE_DROP, [thresholds[c], fronts[c], 0.0, -0.0, -base[0]]])
        if c % 4 == 3:
            pool = np.concatenate([pool, [np.nan, np.inf, -np.inf]])
        pool = pool.astype(real)
        fb[:, c] = rng.choice(pool, STEPS)
        fa[:, c] = rng.choice(pool, STEPS)
        # the speed: the same pool, so that |v| meets the front velocity and its own peaks exactly
        v[:, c] = rng.choice(pool, STEPS) * rng.choice(np.array([1.0, -1.0], dtype=real), STEPS)
        # a resultant exactly at the threshold: force above 0, force below the threshold
        hits = rng.choice(np.arange(2, STEPS), 20, replace=False)
        fb[hits, c] = real(thresholds[c])
        fa[hits, c] = real(0.0)
    # a first step that arrives nowhere (NaN resultant and speed) but sets the floor contact's peak,
    # then a step at rest: a zero resultant and a zero speed, which arrive exactly where the
    # threshold (or the front velocity) is zero — the one case the peaks' starting value 0 does not
    # cover, so only the gate's threshold bound can fire there
    fb[0], fa[0], v[0] = real(1.0), real(np.nan), real(np.nan)
    fb[1], fa[1], v[1] = real(0.5), real(0.5), real(0.0)
    return fb, fa, v


@pytest.fixture(scope="module", params=["float64", "float32"])
def precision(request):
    return request.param


def test_a_gated_sphere_keeps_every_bit_of_the_ungated_update(precision):
    real = wp.float64 if precision == "float64" else wp.float32
    f64 = wp.float64
    track_sphere = make_sphere_wave_tracker()
    _, wave_gate, wave_quiet, wave_update = make_wave_gates()

    @wp.kernel(module="unique", enable_backward=False)
    def run(fb: wp.array2d(dtype=real), fa: wp.array2d(dtype=real), v: wp.array2d(dtype=real), thresholds: wp.array(dtype=f64),
            fronts: wp.array(dtype=f64), plain: wp.array3d(dtype=f64), gated: wp.array3d(dtype=f64),
            plain_steps: wp.array3d(dtype=f64), gated_steps: wp.array3d(dtype=f64), updates: wp.array(dtype=int)):
        c = wp.tid()
        threshold = thresholds[c]
        front = fronts[c]
        gate = wave_gate(c, 0, threshold, front, gated)
        count = int(0)
        for k in range(fb.shape[0]):
            t = f64(k) * f64(1.0e-6)
            track_sphere(c, 0, t, fb[k, c], fa[k, c], v[k, c], threshold, front, plain)
            if wave_quiet(fb[k, c], fa[k, c], v[k, c], gate) == 0:
                gate = wave_update(c, 0, t, fb[k, c], fa[k, c], v[k, c], threshold, front, gated)
                count = count + 1
            for q in range(wp.static(SLOTS)):
                plain_steps[k, q, c] = plain[q, 0, c]
                gated_steps[k, q, c] = gated[q, 0, c]
        updates[c] = count

    rng = np.random.default_rng(20261217)
    np_real = np.float64 if precision == "float64" else np.float32
    thresholds = rng.uniform(0.5, 3.0, COLUMNS)
    thresholds[::6] = 0.0  # a zero threshold: every resultant ≥ 0 arrives
    fronts = rng.uniform(0.2, 2.0, COLUMNS)
    fronts[1::6] = 0.0
    # thresholds representable in the state's precision, so that a value can equal them exactly
    thresholds = thresholds.astype(np_real).astype(np.float64)
    fronts = fronts.astype(np_real).astype(np.float64)
    fb, fa, v = sequences(rng, np_real, thresholds, fronts)
    arrays = {name: wp.array(a, device="cpu") for name, a in (("fb", fb), ("fa", fa), ("v", v))}
    plain = wp.array(initial_accumulators(COLUMNS), dtype=wp.float64, device="cpu")
    gated = wp.array(initial_accumulators(COLUMNS), dtype=wp.float64, device="cpu")
    plain_steps = wp.zeros((STEPS, SLOTS, COLUMNS), dtype=wp.float64, device="cpu")
    gated_steps = wp.zeros((STEPS, SLOTS, COLUMNS), dtype=wp.float64, device="cpu")
    updates = wp.zeros(COLUMNS, dtype=int, device="cpu")
    wp.launch(run, dim=COLUMNS, device="cpu",
              inputs=[arrays["fb"], arrays["fa"], arrays["v"], wp.array(thresholds, dtype=wp.float64, device="cpu"),
                      wp.array(fronts, dtype=wp.float64, device="cpu"), plain, gated, plain_steps, gated_steps, updates])
    a, b = plain_steps.numpy(), gated_steps.numpy()
    # bit for bit, NaN included, after every step
    different = np.argwhere(a.view(np.uint64) != b.view(np.uint64))
    assert different.size == 0, f"first differences (step, slot, column): {different[:5].tolist()}"
    # the sequences exercise what they claim: arrivals, fronts, pulses that pass, peaks met again
    final = a[-1]
    assert (final[PARTICLE_SLOTS.index("arrival_time")] >= 0).mean() > 0.5
    assert (final[PARTICLE_SLOTS.index("front_time")] >= 0).mean() > 0.5
    assert (final[PARTICLE_SLOTS.index("pulse_force_peak")] < 0).any(), "some pulse must pass (its peak stored negated)"
    # and the gate does skip: most steps change nothing
    assert updates.numpy().mean() < 0.6 * STEPS
