"""The lanes kernel (one block of threads per column, one lane per sphere) against the one-thread
kernel: the same state bit for bit, the same series, summaries and Poincaré samples, the same
freezing, whatever the chunking (issue 7, bar 5)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import colsim
from colsim.engine.kernels.features import KernelFeatures
from colsim.engine.initial import initial_arrays
from colsim.engine.kernels.lanes import LANES_PARTICLES_MAX, lanes_unsupported, lanes_width
from colsim.engine.launch import ChunkLauncher, choose_kernel, lanes_pay_off
from colsim.engine.model import build_model
from colsim.engine.runner import prepare
from colsim.engine.state import State
from conftest import scene
from engine_cases import LANES_SCENES, NAN_LAW, PULL_LAW, tapped_nan, tapped_pulling

SCENES = LANES_SCENES


def run_both(s: colsim.Scene, device: str) -> tuple[colsim.Result, colsim.Result]:
    """The scene on the one-thread kernel (its own chunking) and on the lanes kernel in chunks of 7 samples."""
    thread = colsim.simulate(s.with_value("run.kernel", "thread"), device=device)
    lanes = colsim.simulate(s.with_value("run.kernel", "lanes"), device=device, chunk_samples=7)
    assert (thread.info.kernel, lanes.info.kernel) == ("thread", "lanes")
    assert lanes.info.launches >= 3
    return thread, lanes


def assert_same(thread: colsim.Result, lanes: colsim.Result) -> None:
    """Bit for bit: the state, every series, summary and Poincaré sample (NaN where NaN)."""
    for part in ("final_state", "series", "summary", "poincare"):
        expected, got = getattr(thread, part), getattr(lanes, part)
        assert expected.keys() == got.keys(), part
        for name, values in expected.items():
            np.testing.assert_array_equal(got[name], values, err_msg=f"{part} {name}")


@pytest.mark.same_build
@pytest.mark.parametrize("name", list(SCENES))
def test_lanes_kernel_matches_the_thread_kernel_bitwise(name, device):
    thread, lanes = run_both(scene(**SCENES[name]), device)
    assert thread.info.particle_steps_done > 0
    if thread.series:
        assert np.nanmax(np.abs(np.diff(thread.series[next(iter(thread.series))], axis=1))) > 0  # the columns move
    assert_same(thread, lanes)


def test_taps_scene_exercises_what_it_compares():
    """The bitwise comparison above is not vacuous: Poincaré samples, collisions and peaks are there."""
    thread, lanes = run_both(scene(**SCENES["taps with Poincaré phases"]), "cpu")
    assert np.all(np.isfinite(lanes.poincare["poincare_mass_center"]))
    assert lanes.poincare["poincare_mass_center"].shape == (3, 3, 3)
    assert np.all(lanes.summary["collisions"] > 0) and np.all(lanes.summary["floor_force_max"] > 0)
    assert np.unique(lanes.summary["max_overlap"]).size == 3


def test_one_column_comes_to_rest_and_one_does_not():
    thread, lanes = run_both(scene(**SCENES["stop at rest"]), "cpu")
    rest = lanes.summary["rest_time"]
    assert 0.05 < rest[0] < 0.15 and np.isnan(rest[1])
    assert_same(thread, lanes)


@pytest.mark.same_build
def test_nonfinite_columns_freeze_the_same_way():
    colsim.load_plugin(NAN_LAW)
    thread, lanes = run_both(tapped_nan([0.3, 0.5, 0.9], [1.0, 5e-6, 2e-5]), "cpu")
    np.testing.assert_array_equal(lanes.summary["nonfinite"], [0.0, 1.0, 1.0])
    assert np.isnan(lanes.final_state["velocity"][:, 1]).any()
    assert_same(thread, lanes)


@pytest.mark.same_build
def test_pulling_columns_freeze_the_same_way():
    colsim.load_plugin(PULL_LAW)
    thread, lanes = run_both(tapped_pulling([0.3, 0.5, 0.9], [1.0, 5e-6, 2e-5]), "cpu")
    np.testing.assert_array_equal(lanes.summary["force_negative"], [0.0, 1.0, 1.0])
    assert_same(thread, lanes)


def test_one_launch_equals_many():
    """Chunks cut through taps and Poincaré instants change no bit of the state or the series."""
    s = scene(**SCENES["taps with Poincaré phases"]).with_value("run.duration", 0.06).with_value("run.kernel", "lanes")
    _, model, features, device = prepare(s, device="cpu")
    assert features.kernel == "lanes"

    def run(ends: list[int]):
        state = State.initial(model, features, initial_arrays(model, features.history_size), device)
        launcher = ChunkLauncher(model, features, device)
        launcher.load()
        buffer = launcher.series_buffer(model.sample_count)
        parts = []
        for end in ends:
            begin = state.sample_index
            launcher.advance(state, end, buffer)
            parts.append(buffer.numpy()[:, :, : end - begin].copy())  # a CPU buffer's numpy() is a view
        return state.to_arrays(), np.concatenate(parts, axis=2), launcher.launches

    one_state, one_series, one_launches = run([model.sample_count])
    many_state, many_series, many_launches = run([1, 2, 7, 20, 33, 45, model.sample_count])
    assert (one_launches, many_launches) == (1, 7)
    np.testing.assert_array_equal(many_series, one_series)
    for name, values in one_state.items():
        np.testing.assert_array_equal(many_state[name], values, err_msg=name)


def test_auto_never_picks_lanes_on_the_cpu():
    s = scene(**SCENES["taps with Poincaré phases"])
    _, model, features, _ = prepare(s, device="cpu")
    assert s.run.kernel == "auto" and features.kernel == "thread" and "kernel=thread" in features.key()
    assert choose_kernel(features, "auto", "cpu", 1).kernel == "thread"
    assert choose_kernel(features, "lanes", "cpu", 1).kernel == "lanes"
    assert "kernel=lanes" in choose_kernel(features, "lanes", "cpu", 1).key()


def test_auto_picks_lanes_on_a_card_the_sweep_cannot_fill():
    """An H100 (132 SMs) keeps 32 blocks per SM resident: up to 4,224 columns of 4 … 64 spheres."""
    assert lanes_pay_off(600, 20, 132) and lanes_pay_off(4224, 20, 132) and lanes_pay_off(4224, 64, 132)
    assert not lanes_pay_off(4225, 20, 132) and not lanes_pay_off(2**17, 20, 132)
    assert lanes_pay_off(600, 4, 132) and not lanes_pay_off(600, 3, 132)


@pytest.mark.parametrize("change, reason", [
    ({"run.integrator": "velocity_verlet"}, "integrator"),
    ({"record.summary": ["arrival_time"]}, "wave"),
    ({"record.summary": ["floor_work"]}, "energy"),
    ({"record.summary": ["restitution_effective"]}, "momentum_peak"),
    ({"column.particles": LANES_PARTICLES_MAX + 1}, "N ="),
    ({"record.spheres": [2], "record.series": ["sphere_velocity"]}, "per-sphere series sphere_velocity_2"),
])
def test_unsupported_features_fall_back_to_the_thread_kernel(change, reason):
    s = scene(**SCENES["static start"])
    for path, value in change.items():
        s = s.with_value(path, value)
    features = build_model(s).features()
    assert reason in lanes_unsupported(features)
    assert choose_kernel(features, "lanes", "cpu", 1).kernel == "thread"
    result = colsim.simulate(s.with_value("run.kernel", "lanes").with_value("run.duration", 0.005), device="cpu")
    assert result.info.kernel == "thread"


def test_lanes_width_is_a_multiple_of_the_warp_that_holds_every_sphere():
    assert [lanes_width(n) for n in (1, 20, 32, 33, 64)] == [32, 32, 32, 64, 64]
    features = build_model(scene(**SCENES["static start"])).features()
    assert lanes_unsupported(features) is None
    assert lanes_unsupported(replace(features, particle_max=65)) is not None
    assert isinstance(features, KernelFeatures) and features.kernel == "thread"


def test_the_kernel_cannot_be_swept():
    with pytest.raises(colsim.SceneError, match="run.kernel"):
        build_model(scene(sweep={"run.kernel": ["thread", "lanes"]}))
    with pytest.raises(colsim.SceneError, match="run.kernel"):
        scene(run={"kernel": "warps"})
