"""``colsim bench``: the smoke suite's record is self-describing and its reference loops integrate
the same column as colsim.  No timing is asserted here: speed bars live in bench/ runs only."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

import colsim
from colsim.bench.cases import SUITES, bench_scene
from colsim.bench.references import colsim_checksum, run_c
from colsim.machine import cpu_model
from cli_helpers import colsim_cli


def test_smoke_suite_record_describes_machine_cases_and_references(tmp_path: Path, capsys):
    output = tmp_path / "bench.json"
    out = colsim_cli(capsys, "bench", "--suite", "smoke", "--device", "cpu", "-o", output, "--notes", "test")
    assert out.code == 0, out.err
    record = json.loads(output.read_text())
    assert record["format"] == "colsim-bench" and record["suite"] == "smoke" and record["notes"] == "test"
    machine = record["machine"]
    assert machine["cpu_model"] == cpu_model() and machine["card"].startswith(cpu_model()) and machine["device"] == "cpu"
    assert {"date", "hostname", "cpu_count", "load_average", "warp", "colsim"} <= set(machine)
    assert record["complete"] is True
    groups = {c["group"] for c in record["cases"]}
    assert {"columns", "particles", "law", "diagnostics", "reference"} <= groups
    assert {c["law"] for c in record["cases"] if c["group"] == "law"} == set(colsim.laws())
    for case in record["cases"]:
        for key in ("precision", "columns", "particles", "particle_steps_per_s", "wall_time", "simulated_time", "dt", "memory"):
            assert key in case, key
        assert np.isclose(case["particle_steps"], case["columns"] * case["particles"] * case["steps"], rtol=1e-12)
        assert case["memory"]["host_python_peak"] > 0 and case["memory"]["device_arrays"] > 0
    reference = next(c for c in record["cases"] if c["group"] == "reference")
    assert reference["references"]["numpy"]["ns_per_particle_step"] > 0
    assert set(reference["ratio"]) == set(reference["references"]) - {n for n, r in reference["references"].items() if "unavailable" in r}
    assert "throughput vs column count" in out.out and "colsim vs the C and NumPy loops" in out.out
    assert "LIGGGHTS" in out.out
    again = colsim_cli(capsys, "bench", "--from-json", output)
    assert again.code == 0 and again.out == out.out


def test_a_suite_stopped_part_way_keeps_the_cases_it_measured(tmp_path: Path, capsys, monkeypatch):
    """The record is rewritten after every case: a failure in the third case leaves the first two
    on disk, marked incomplete, and the CLI says what failed without a traceback."""
    import colsim.bench.suite as suite_module

    real = suite_module.measure_case
    calls = []

    def failing(case, **kwargs):
        calls.append(case)
        if len(calls) == 3:
            raise colsim.SceneError("run.device", "cpu", "a device that does not fail in this test")
        return real(case, **kwargs)

    monkeypatch.setattr(suite_module, "measure_case", failing)
    output = tmp_path / "bench.json"
    out = colsim_cli(capsys, "bench", "--suite", "smoke", "--device", "cpu", "-o", output)
    assert out.code == 2 and "Traceback" not in out.err and "run.device" in out.err
    record = json.loads(output.read_text())
    assert record["complete"] is False and len(record["cases"]) == 2
    shown = colsim_cli(capsys, "bench", "--from-json", output)
    assert shown.code == 0 and "incomplete record" in shown.out


def test_c_reference_integrates_the_same_column_as_colsim():
    """The C loop (gap form, leap-frog, Walton–Braun `follow`) ends where colsim ends: one tap of
    four 5-sphere columns, float64, the same dt and steps.  Without a C compiler the suite says
    so instead of a number."""
    case = SUITES["smoke"].cases[-1]
    result = colsim.simulate(bench_scene(case, duration=0.05, device="cpu"))
    out = run_c(result.info.model, "float64")
    if shutil.which("gcc") is None and shutil.which("cc") is None:
        assert out == "no C compiler (gcc or cc) on PATH"
        return
    assert out.particle_steps == result.info.particle_steps_done
    assert np.isclose(out.checksum, colsim_checksum(result), rtol=1e-9, atol=0)
