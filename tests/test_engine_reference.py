"""The Warp kernel against an independent NumPy stepping, bitwise column independence, and
energy conservation of the elastic limit (docs/physics.md §3)."""

from __future__ import annotations

import numpy as np
import pytest

import colsim
from conftest import scene
from colsim.bench.reference_numpy import simulate_reference


def tapped_sweep(**extra):
    sweep = {"contact.k1": [2.0e5, 2.8e5, 4.0e5], "contact.restitution": [0.5, 0.9, 1.0], "floor.amplitude": [0.3, 0.5, 1.0], "mode": "zip"}
    return scene(
        column={"particles": 5},
        contact={"law": "walton_braun", "reload": "follow"},
        floor={"motion": "taps", "frequency": 50.0, "relaxation": 0.005, "taps": 2},
        run={"duration": 0.02},
        record={"interval": 1e-4, "series": ["mass_center", "kinetic_energy"], "summary": []},
        sweep=sweep,
        **extra,
    )


def test_kernel_matches_numpy_reference(device):
    s = tapped_sweep()
    result = colsim.simulate(s, device=device)
    model = colsim.engine.model.build_model(s)
    mc, ke = simulate_reference(
        n=5, d=model.diameter, m=model.mass, g=model.gravity, k1=model.coefficients_pair[:, 0], e=np.array([0.5, 0.9, 1.0]),
        follow=np.ones(3, bool), amplitude=model.floor_amplitude, frequency=np.full(3, 50.0), relaxation=np.full(3, 0.005),
        taps=model.floor_taps, start=model.floor_start, dt=model.dt, steps_per_sample=model.steps_per_sample,
        samples=model.sample_count, interval=model.interval)
    assert np.max(ke) > 1e-4  # the taps really moved the columns
    np.testing.assert_allclose(result.series["mass_center"], mc, rtol=1e-9)
    np.testing.assert_allclose(result.series["kinetic_energy"], ke, rtol=1e-9, atol=1e-9 * ke.max())


def test_column_is_bitwise_independent_of_its_neighbours():
    """A column's trajectory is identical alone and among 1,000 columns of other parameters."""
    base = dict(column={"particles": 8}, floor={"motion": "taps", "amplitude": 0.5, "frequency": 10.0, "taps": 1},
                run={"duration": 0.12}, record={"interval": 1e-3, "series": ["mass_center", "kinetic_energy", "floor_force"],
                                                 "summary": ["max_overlap", "collisions"]})
    alone = colsim.simulate(scene(**base, contact={"k1": 2.8e5, "restitution": 0.9}), device="cpu")
    rng = np.random.default_rng(7)
    k1 = list(rng.uniform(1e5, 1e6, 1000))
    e = list(rng.uniform(0.2, 1.0, 1000))
    amplitude = list(rng.uniform(0.1, 2.0, 1000))
    k1[613], e[613], amplitude[613] = 2.8e5, 0.9, 0.5
    crowd = colsim.simulate(scene(**base, contact={}, sweep={"contact.k1": k1, "contact.restitution": e, "floor.amplitude": amplitude, "mode": "zip"}),
                            device="cpu")
    for name, values in alone.series.items():
        assert np.array_equal(values[0], crowd.series[name][613]), name
    for name, values in alone.summary.items():
        assert np.array_equal(values[0], crowd.summary[name][613]), name


def elastic_column_energy(substeps: float):
    s = scene(
        column={"particles": 20},
        contact={"law": "walton_braun", "k1": 2.8e5, "restitution": 1.0},
        floor={"motion": "taps", "amplitude": 0.5, "frequency": 10.0, "taps": 1},
        run={"duration": 1e6 * np.pi * np.sqrt(5.0265e-3 / (2 * 2.8e5)) / 50, "substeps": substeps},
        record={"interval": 1e-3, "series": ["total_energy"], "summary": []},
    )
    result = colsim.simulate(s, device="cpu")
    after_tap = result.time > 0.06
    return result.time[after_tap], result.series["total_energy"][0, after_tap], result


def test_elastic_column_has_no_secular_energy_drift():
    """e = 1: over 10⁶ steps the mean energy of the last tenth equals the first tenth's within 1e-3,
    and the energy's spread shrinks when n doubles: leap-frog's energy error is O(dt²) between
    contact events, measured as the spread within 0.1 s windows (median over the run) — the slow
    wander of a chaotic column between windows is not an integration error."""
    time_50, energy_50, result = elastic_column_energy(50)
    assert result.info.steps_done >= 1e6
    tenth = len(energy_50) // 10
    first, last = energy_50[:tenth].mean(), energy_50[-tenth:].mean()
    assert abs(last - first) / first < 1e-3
    time_100, energy_100, _ = elastic_column_energy(100)

    def spread(time, energy, window=0.1):
        k = int(round(window / (time[1] - time[0])))
        m = len(energy) // k
        return np.median(energy[: m * k].reshape(m, k).std(axis=1))

    assert spread(time_100, energy_100) < spread(time_50, energy_50) / 2


@pytest.mark.same_build
def test_mixed_particle_counts_match_uniform_runs():
    """Columns of different N in one sweep (guarded kernel) equal their own uniform runs."""
    base = dict(floor={"motion": "taps", "amplitude": 0.5, "frequency": 10.0, "taps": 1}, run={"duration": 0.1},
                record={"interval": 1e-3, "series": ["mass_center", "kinetic_energy"], "summary": ["max_overlap", "collisions"]})
    mixed = colsim.simulate(scene(**base, sweep={"column.particles": [1, 7, 20]}), device="cpu")
    for column, n in enumerate([1, 7, 20]):
        alone = colsim.simulate(scene(**base, column={"particles": n}), device="cpu")
        for name, values in alone.series.items():
            np.testing.assert_array_equal(values[0], mixed.series[name][column], err_msg=f"N={n} {name}")
        for name, values in alone.summary.items():
            np.testing.assert_array_equal(values[0], mixed.summary[name][column], err_msg=f"N={n} {name}")


def test_long_columns_use_runtime_loops_and_match_numpy():
    """Above the unrolling limit the kernel loops at run time; it must agree with the reference too."""
    from colsim.engine.kernels.features import UNROLL_PARTICLES_MAX

    n = UNROLL_PARTICLES_MAX + 12
    s = tapped_sweep().with_value("column.particles", n)
    model = colsim.engine.model.build_model(s)
    assert not model.features().unrolled
    result = colsim.simulate(s, device="cpu")
    mc, ke = simulate_reference(
        n=n, d=model.diameter, m=model.mass, g=model.gravity, k1=model.coefficients_pair[:, 0], e=np.array([0.5, 0.9, 1.0]),
        follow=np.ones(3, bool), amplitude=model.floor_amplitude, frequency=np.full(3, 50.0), relaxation=np.full(3, 0.005),
        taps=model.floor_taps, start=model.floor_start, dt=model.dt, steps_per_sample=model.steps_per_sample,
        samples=model.sample_count, interval=model.interval)
    np.testing.assert_allclose(result.series["mass_center"], mc, rtol=1e-9)
    np.testing.assert_allclose(result.series["kinetic_energy"], ke, rtol=1e-9, atol=1e-9 * ke.max())


def test_threads_give_bitwise_identical_results():
    """Columns split across CPU threads give exactly the one-thread results (and state)."""
    s = scene(floor={"motion": "taps", "amplitude": 0.5, "frequency": 10.0, "taps": 2, "relaxation": 0.05},
              run={"duration": 0.15}, record={"interval": 1e-3, "series": ["mass_center", "kinetic_energy"],
                                              "summary": ["max_overlap", "collisions", "stopping_time"], "poincare": [0.0, 0.3]},
              sweep={"column.particles": [3, 9, 20, 14, 5], "contact.restitution": [0.6, 0.9], "mode": "product"})
    one = colsim.simulate(s, device="cpu", threads=1)
    for threads in (2, 3):
        many = colsim.simulate(s, device="cpu", threads=threads)
        assert many.info.threads == threads
        for name in one.series:
            np.testing.assert_array_equal(one.series[name], many.series[name])
        for name in one.summary:
            np.testing.assert_array_equal(one.summary[name], many.summary[name])
        for name in one.poincare:
            np.testing.assert_array_equal(one.poincare[name], many.poincare[name])
        for name in one.final_state:
            np.testing.assert_array_equal(one.final_state[name], many.final_state[name])
