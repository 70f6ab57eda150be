"""The CPU-runnable logic of bench/lanes_gpu.py at tiny size: both kernels timed, states compared, JSON written."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from colsim.report import preset_directory

SCRIPT = Path(__file__).resolve().parents[1] / "bench" / "lanes_gpu.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("lanes_gpu", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_bifurcation_scene_is_the_dissertations_sweep(bench):
    s = bench.bifurcation_scene(600, 20, 100, "float32", None, 1)
    assert s.column_count == 600 and s.column.particles == 20 and s.floor.taps == 100
    assert s.run.duration == pytest.approx(100 * 0.45) and s.record.poincare == (0.0,)
    amplitudes = dict(s.sweep.axes)["floor.amplitude"]
    assert min(amplitudes) == pytest.approx(0.05) and max(amplitudes) == pytest.approx(3.0)


def test_a_tiny_cpu_run_times_both_kernels_and_finds_their_states_equal(bench, tmp_path, capsys):
    report = bench.main(["--device", "cpu", "--columns", "3", "--taps", "1", "--duration", "0.006", "--precisions", "float64", "--out", str(tmp_path)])
    assert [row["kernel"] for row in report["rows"]] == ["thread", "lanes"]
    assert all(row["wall_s"] > 0 and row["particle_steps"] > 0 for row in report["rows"])
    assert report["rows"][0]["particle_steps"] == report["rows"][1]["particle_steps"]
    check = report["agreement"]["float64"]
    assert check["state_bitwise"] and check["poincare_bitwise"] and check["series_bitwise"] and check["summary_bitwise"]
    assert max(check["state_max_abs_diff"].values()) == 0.0
    assert report["speedup"]["float64"] == pytest.approx(report["rows"][0]["wall_s"] / report["rows"][1]["wall_s"])
    assert report["auto_kernel"] == "thread"
    assert json.loads((tmp_path / "lanes_gpu.json").read_text()) == json.loads(json.dumps(report))
    printed = capsys.readouterr().out
    assert "bitwise equal" in printed and "time to solution" in printed


@pytest.mark.same_build
def test_the_preset_file_is_cut_to_a_few_taps(bench, tmp_path):
    preset = preset_directory() / "bifurcation_vs_amplitude.toml"
    s = bench.scene_file(preset, 2, "float32", None)
    assert s.floor.taps == 2 and s.run.precision == "float32" and s.column_count == 1200
    assert s.run.duration == pytest.approx(2 * (0.05 + 0.4))
    report = bench.main(["--device", "cpu", "--scene", str(preset), "--taps", "1", "--duration", "0.002", "--precisions", "float64",
                         "--out", str(tmp_path)])
    assert report["scene"]["columns"] == 1200 and report["scene"]["phases"] == 100
    assert report["agreement"]["float64"]["state_bitwise"] and report["agreement"]["float64"]["series_bitwise"]
