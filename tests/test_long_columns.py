"""The longest columns a scene allows (N = 10⁵) on the CPU.

The one-thread kernel keeps a column of more than UNROLL_PARTICLES_MAX spheres in per-thread arrays
on the thread's stack: about 84 bytes per sphere, 8.7 MB at N = 10⁵, more than the 8 MiB a
Linux thread gets by default (the run died with a segmentation fault).  colsim runs such shards
in threads started with :func:`colsim.engine.shards.cpu_stack_bytes` of stack.  The run goes in a
subprocess, so that a regression fails this test instead of killing the test session.
"""

from __future__ import annotations

import importlib.resources
import json
import subprocess
import sys
import textwrap

import pytest

from colsim.engine.kernels.features import UNROLL_PARTICLES_MAX
from colsim.engine.model import build_model
from colsim.engine.shards import STACK_PLAIN, cpu_stack_bytes, run_with_stack
from colsim.scene.shorttime import WAVE_SCENE, builtin_scene, wave_scene

STEPS = 12

RUN = textwrap.dedent(f"""
    import json, sys
    import numpy as np
    import colsim
    from colsim.engine.model import build_model
    scene = colsim.load_scene(sys.argv[1]).with_value("column.particles", 100_000).with_value("gravity.g", 0.0)
    scene = scene.with_value("ensemble.members", 1).with_value("record.interval", 1e-4)
    dt = float(build_model(scene).dt[0])
    result = colsim.simulate(scene.with_value("run.duration", {STEPS} * dt), device="cpu")
    v = np.asarray(result.final_state["velocity"])  # (sphere, column)
    moving = [int(np.flatnonzero(v[:, c])[-1]) + 1 if np.any(v[:, c]) else 0 for c in range(v.shape[1])]
    print(json.dumps({{"moving": moving, "finite": bool(np.all(np.isfinite(v))), "momentum": [float(x) for x in v.sum(axis=0)],
                      "columns": int(v.shape[1]), "steps": result.info.particle_steps_done / v.size}}))
""")


def test_a_column_of_the_most_spheres_a_scene_allows_runs_on_the_cpu_and_the_pulse_stays_causal():
    """The default scene's four columns with 10⁵ touching spheres each and no gravity, tapped for
    12 or more steps (its kernel's frame: 8.66 MB, measured): the run ends, every velocity is
    finite, after S steps exactly spheres 1 … S − 1 move (a leap-frog step carries a disturbance one
    contact up), and the column's momentum points upwards."""
    scene = importlib.resources.files("colsim") / "scenes" / "default.toml"
    with importlib.resources.as_file(scene) as path:
        done = subprocess.run([sys.executable, "-c", RUN, str(path)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"exit {done.returncode}: {done.stderr[-3000:]}"
    record = json.loads(done.stdout.strip().splitlines()[-1])
    assert record["columns"] == 4 and record["finite"]
    assert STEPS <= record["steps"] < 2 * STEPS  # (the run ends at a whole sample)
    # the floor starts level with sphere 1's bottom: the first step's drift makes the floor contact,
    # and each step moves the pulse exactly one sphere further up
    assert all(moving == record["steps"] - 1 for moving in record["moving"]), record
    assert all(p > 0 for p in record["momentum"]), record


def test_the_stack_estimate_covers_long_columns_only():
    short = build_model(wave_scene(builtin_scene(WAVE_SCENE)).with_value("column.particles", UNROLL_PARTICLES_MAX)).features()
    assert cpu_stack_bytes(short) == 0  # unrolled: the state lives in registers
    sizes = {}
    for n in (UNROLL_PARTICLES_MAX + 1, 10_000, 100_000):
        sizes[n] = cpu_stack_bytes(build_model(wave_scene(builtin_scene(WAVE_SCENE)).with_value("column.particles", n)).features())
    assert sizes[UNROLL_PARTICLES_MAX + 1] < sizes[10_000] < STACK_PLAIN < 8_664_888 < sizes[100_000]  # the measured frame at 10⁵


def test_jobs_in_threads_with_their_own_stack_keep_order_and_raise():
    import threading

    names = run_with_stack(lambda k: (k, threading.current_thread().name), [(k,) for k in range(3)], 16 << 20)
    assert [k for k, _ in names] == [0, 1, 2] and len({name for _, name in names}) == 3
    before = threading.stack_size()

    def fail(k):
        if k == 1:
            raise ValueError("shard 1 failed")
        return k

    with pytest.raises(ValueError, match="shard 1 failed"):
        run_with_stack(fail, [(0,), (1,), (2,)], 16 << 20)
    assert threading.stack_size() == before
