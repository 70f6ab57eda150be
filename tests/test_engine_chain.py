"""The chain kernel (one block per long column, several spheres per thread) against the one-thread
kernel: the same state, series, summaries, Poincaré samples, wave records and freezes bit for bit
(issue 17).  Small chains with few threads per block so that every thread holds several spheres,
and a chain that ends inside a thread's spheres."""

from __future__ import annotations

import numpy as np
import pytest

import colsim
from colsim.engine.kernels import chain
from colsim.engine.kernels.chain import chain_shape, chain_unsupported
from colsim.engine.launch import CHAIN_AUTO_LOCAL_PARTICLES, chain_pays_off, choose_kernel
from colsim.engine.runner import prepare
from colsim.scene.shorttime import wave_scene
from conftest import scene
from engine_cases import LANES_SCENES, NAN_LAW, tapped_nan


def run_both(s: colsim.Scene, threads: int, monkeypatch) -> tuple[colsim.Result, colsim.Result]:
    monkeypatch.setattr(chain, "CHAIN_THREADS", threads)
    thread = colsim.simulate(s.with_value("run.kernel", "thread"), device="cpu")
    chained = colsim.simulate(s.with_value("run.kernel", "chain"), device="cpu", chunk_samples=7)
    assert (thread.info.kernel, chained.info.kernel) == ("thread", "chain")
    assert chained.info.launches >= 2
    return thread, chained


def assert_same(thread: colsim.Result, chained: colsim.Result) -> None:
    for part in ("final_state", "series", "summary", "poincare"):
        expected, got = getattr(thread, part), getattr(chained, part)
        assert expected.keys() == got.keys(), part
        for name, values in expected.items():
            np.testing.assert_array_equal(got[name], values, err_msg=f"{part} {name}")


@pytest.mark.same_build
@pytest.mark.parametrize("name, threads", [("taps with Poincaré phases", 2), ("mixed N, float32, 64 lanes", 3),
                                           ("mixed N, float32, 64 lanes", 1)])  # 40 spheres on one thread: per-thread arrays
def test_chain_kernel_matches_the_thread_kernel_bitwise(name, threads, monkeypatch):
    thread, chained = run_both(scene(**LANES_SCENES[name]), threads, monkeypatch)
    assert thread.info.particle_steps_done > 0
    assert np.nanmax(np.abs(np.diff(thread.series[next(iter(thread.series))], axis=1))) > 0  # the columns move
    assert_same(thread, chained)


@pytest.mark.parametrize("threads", [8, 2])
def test_wave_records_match_bitwise(threads, monkeypatch):
    """The wave study's per-sphere series and arrival records, 40 beads at 5 per thread (registers)
    and at 20 per thread (more than CHAIN_UNROLL_MAX: per-thread arrays, as a chain of 10⁴ beads
    on 256 threads has)."""
    s = wave_scene(colsim.load_scene(colsim.__path__[0] + "/scenes/wave.toml"), spheres=[1, 7, 20, 40]).with_value("run.duration", 1.5e-3)
    assert (40 // threads > chain.CHAIN_UNROLL_MAX) == (threads == 2)
    thread, chained = run_both(s, threads, monkeypatch)
    assert np.all(thread.summary["arrival_time"][:, :10] > 0)  # the pulse reached the first spheres
    assert np.nanmax(np.abs(thread.series["sphere_position_20"])) > 0
    assert_same(thread, chained)


@pytest.mark.same_build
def test_nonfinite_columns_freeze_the_same_way(monkeypatch):
    colsim.load_plugin(NAN_LAW)
    thread, chained = run_both(tapped_nan([0.3, 0.5, 0.9], [1.0, 5e-6, 2e-5]), 2, monkeypatch)
    np.testing.assert_array_equal(chained.summary["nonfinite"], [0.0, 1.0, 1.0])
    assert_same(thread, chained)


def test_chain_shape_holds_every_sphere():
    for n in (1, 31, 65, 1000, 10_000, 100_000):
        for threads in (32, 256, 1024):
            block, per_thread = chain_shape(n, threads)
            assert block % 32 == 0 and block * per_thread >= n and (block - 32) * per_thread < n
            assert block <= max(32, threads) + 31


def test_auto_picks_chain_only_for_long_columns_that_leave_the_card_idle():
    assert chain_pays_off(20, 1000, 132) and chain_pays_off(204, 100, 132) and chain_pays_off(1, 10_000, 132)
    assert not chain_pays_off(2**17, 1000, 132) and not chain_pays_off(20, 40, 132)
    # too long for one thread's local memory on a card: the chain kernel however many columns
    assert chain_pays_off(2**17, CHAIN_AUTO_LOCAL_PARTICLES + 1, 132) and not chain_pays_off(2**17, CHAIN_AUTO_LOCAL_PARTICLES, 132)
    _, _, features, _ = prepare(scene(column={"particles": 100}), device="cpu")
    assert choose_kernel(features, "auto", "cpu", 1).kernel == "thread"  # no GPU here: auto keeps one thread per column
    assert choose_kernel(features, "chain", "cpu", 1).kernel == "chain"
    _, _, verlet, _ = prepare(scene(column={"particles": 100}, run={"integrator": "velocity_verlet"}), device="cpu")
    assert chain_unsupported(verlet) == "integrator velocity_verlet"
    assert choose_kernel(verlet, "chain", "cpu", 1).kernel == "thread"  # not carried: the one-thread kernel runs it
