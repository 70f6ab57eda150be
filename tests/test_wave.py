"""``colsim wave`` on the built-in steel-bead chain (docs/physics.md §9, dissertation §3.2), checked against theory.

One run of the command (12 columns: bilinear K₁ = 2.8e5 N/m, Hertz, bilinear with eq. (3.4)'s
K̂₁; tap amplitudes a/d = 0.05 … 0.5, a factor 10; the force series of spheres 1, 20, 40) serves
every test of this module that runs a chain.
"""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

import colsim
from cli_helpers import colsim_cli, write_scene
from colsim.analysis.wave import contact_is_leading, equivalent_stiffness, hertz_stiffness, mid_chain, theory_speed_force
from colsim.errors import SceneError
from colsim.contact.law import ContactGeometry
from colsim.engine.model import build_model
from colsim.scene.shorttime import WAVE_SCENE, builtin_scene, default_spheres, wave_scene
from shorttime_helpers import run_command

D, M, K1, E, NU = 0.008, 0.002, 2.8e5, 2.0e11, 0.3
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def wave(tmp_path_factory):
    return run_command(tmp_path_factory.mktemp("wave"), "wave", "--equivalent-k1", "0.001", "--spheres", "1,20,40")


def _columns(wave, variant: str) -> list[dict]:
    rows = [c for c in wave.data["columns"] if c["variant"] == variant]
    assert rows, f"no columns of {variant!r}: {[c['variant'] for c in wave.data['columns']]}"
    return sorted(rows, key=lambda c: c["strength"])


def test_every_law_and_strength_runs_in_one_launch_group(wave):
    assert wave.code == 0, wave.err
    assert len(wave.launched) == 1 and wave.kernels == (1,)  # one kernel, one column set: the whole comparison
    model = wave.launched[0]
    assert model.column_count == 12 and {law.name for law in model.laws} == {"walton_braun", "hertz"}
    strengths = {c["strength"] for c in wave.data["columns"]}
    assert strengths == {0.05, 0.1, 0.2, 0.5} and max(strengths) / min(strengths) == pytest.approx(10.0)
    for title in ("walton_braun (k1 = 2.8e+05 N/m)", "hertz", "how the column speed depends on the pulse strength",
                  "Hertz-equivalent bilinear stiffness (3.4)"):
        assert title in wave.out
    for kind in ("wave-speed", "wave-strength", "wave-force"):
        image = wave.output.with_name(f"wave_{kind}.png")
        assert image.read_bytes().startswith(PNG), kind


def test_json_has_one_record_per_column_and_the_file_keeps_arrivals_and_forces(wave):
    assert len(wave.data["columns"]) == 12
    for record in wave.data["columns"]:
        for key in ("law", "strength", "drive_speed", "pulse_velocity", "pulse_force", "contact_force", "speed_threshold", "speed_front_chain",
                    "speed_upper", "speed", "theory", "ratio", "theory_force", "ratio_force", "ratio_error"):
            assert record[key] is not None, key
        assert record["drive_speed"] == pytest.approx(record["strength"] * D * 2 * math.pi * 10.0)
        assert record["sphere"] == 20 and record["contact_leading"]
    with h5py.File(wave.output) as f:
        assert f["summary/arrival_time"].shape == (12, 40) and f["summary/front_time"].shape == (12, 40)
        assert f["summary/contact_force_peak"].attrs["units"] == "N" and f["series/floor_force"].shape[0] == 12
        for k in (1, 20, 40):  # the force figure's spheres, straight from the device
            assert f[f"series/sphere_force_{k}"].shape == f["series/floor_force"].shape and f[f"series/sphere_force_{k}"].attrs["units"] == "N"
        # the mid-chain amplitude is the device's leading-pulse peak, as the file keeps it
        hertz = [c for c in wave.data["columns"] if c["law"] == "hertz"]
        assert [c["pulse_velocity"] for c in hertz] == [f["summary/pulse_velocity_peak"][c["column"], 19] for c in hertz]
        assert [c["contact_force"] for c in hertz] == [f["summary/contact_force_peak"][c["column"], 20] for c in hertz]
        assert "sphere_force_20" in f["series"] and "bottom_position" not in f["series"]


def test_bilinear_speed_matches_the_linear_chain_and_not_the_strength(wave):
    """Within 3% of d√(K₁/m) = 94.66 m/s; the spread over a factor 10 in strength below 1%."""
    theory = D * math.sqrt(K1 / M)
    assert theory == pytest.approx(94.657, abs=1e-3)
    rows = _columns(wave, "walton_braun (k1 = 2.8e+05 N/m)")
    speeds = np.array([c["speed"] for c in rows])
    np.testing.assert_allclose(speeds, theory, rtol=0.03)
    assert np.ptp(speeds) / speeds.mean() < 0.01
    assert all(c["theory"] == pytest.approx(theory) and c["theory_force"] == pytest.approx(theory) for c in rows)
    # the dissertation's 1e-6 N threshold catches the precursor: faster than the front, and faster for stronger taps
    threshold = [c["speed_threshold"] for c in rows]
    assert min(threshold) > 1.2 * theory and threshold == sorted(threshold)
    comparison = {row["quantity"]: row for row in wave.data["comparison"]}
    front = comparison["v₁^N, main front, bilinear, a/d = 0.5"]
    assert front["dissertation"] == 93.35 and front["colsim"] == pytest.approx(rows[-1]["speed_front_chain"])


def test_hertz_speed_grows_with_the_declared_exponents(wave):
    """Speed ∝ v_m^q and ∝ F^p, with the leading pulse's amplitude at mid-chain: fitted q, p within
    10% of what the Hertz plugin declares (1/5; 1/6 against the peak resultant and the peak contact force)."""
    law = colsim.get_law("hertz")
    rows = _columns(wave, "hertz")
    speed = np.array([c["speed"] for c in rows])
    assert np.all(np.diff(speed) > 0)
    q = np.polyfit(np.log([c["pulse_velocity"] for c in rows]), np.log(speed), 1)[0]
    p = np.polyfit(np.log([c["pulse_force"] for c in rows]), np.log(speed), 1)[0]
    p_contact = np.polyfit(np.log([c["contact_force"] for c in rows]), np.log(speed), 1)[0]
    assert law.wave_speed_exponent == pytest.approx(1 / 6) and law.wave_speed_velocity_exponent == pytest.approx(1 / 5)
    assert q == pytest.approx(law.wave_speed_velocity_exponent, rel=0.10)
    assert p == pytest.approx(law.wave_speed_exponent, rel=0.10) and p_contact == pytest.approx(law.wave_speed_exponent, rel=0.10)
    group = next(g for g in wave.data["strength_dependence"] if g["variant"] == "hertz")
    assert group["exponent_velocity"]["value"] == pytest.approx(q) and group["exponent_contact"]["value"] == pytest.approx(p_contact)


def test_hertz_speed_against_both_forms_of_nesterenkos_theory(wave):
    """At the leading pulse's amplitude the measured speed lies about 1% below the velocity form
    V(v_m) and about 1% above the force form V(F_m), at every strength: the discrete chain's pulse
    carries less contact force for its particle velocity than the long-wave solitary wave (an
    isolated solitary wave from a short tap does the same, examples/wave_solitary_hertz.toml)."""
    rows = _columns(wave, "hertz")
    ratio = np.array([c["ratio"] for c in rows])
    ratio_force = np.array([c["ratio_force"] for c in rows])
    np.testing.assert_allclose(ratio, 1.0, atol=0.02)
    np.testing.assert_allclose(ratio_force, 1.0, atol=0.02)
    assert np.all(ratio < 1.0) and np.all(ratio_force > 1.0)
    assert np.ptp(ratio) < 0.003 and np.ptp(ratio_force) < 0.003  # the same at every strength
    for c in rows:  # both more than the fit's 95% interval away from 1
        assert abs(c["ratio"] - 1) > c["ratio_error"] and abs(c["ratio_force"] - 1) > c["ratio_force_error"]
    group = next(g for g in wave.data["strength_dependence"] if g["variant"] == "hertz")
    assert group["closer_form"] in ("velocity", "force") and "column speed / the law's theory" in wave.out


def test_equivalent_stiffness_arithmetic_and_its_simulated_chain(wave):
    """(3.4) with E = 200 GPa, ν = 0.3: K_H = 6.553e9 N/m^1.5 (the dissertation prints 6.9716e9),
    K̂₁ = 1.853e7 N/m, c = 770 m/s (the dissertation: 1.972e7 N/m, 794 m/s from its own K_H)."""
    k_hertz = math.sqrt(D) / 3 * E / (1 - NU**2)
    assert hertz_stiffness(E, NU, D) == pytest.approx(k_hertz) and k_hertz == pytest.approx(6.5526e9, rel=1e-4)
    hertz = colsim.get_law("hertz")
    values = {"youngs_modulus": np.array([E]), "poisson_ratio": np.array([NU])}
    assert hertz.coefficients(values, ContactGeometry("pair", np.array([D]), np.array([M])))[0][0] == pytest.approx(k_hertz)
    k1 = equivalent_stiffness(k_hertz, D, 0.001)
    assert k1 == pytest.approx(k_hertz * math.sqrt(0.001 * D)) and equivalent_stiffness(6.9716e9, D, 0.001) == pytest.approx(1.972e7, rel=1e-3)
    eq = wave.data["equivalent_stiffness"]
    assert eq["k1"] == pytest.approx(k1) and eq["speed"] == pytest.approx(D * math.sqrt(k1 / M)) and eq["speed"] == pytest.approx(770.1, abs=0.1)
    assert eq["measured_speed"] == pytest.approx(eq["speed"], rel=0.03)
    assert "1.853e+07" in wave.out and "770.1" in wave.out


def test_hertz_wave_speed_agrees_with_the_force_form_of_the_literature():
    """V_s(v_m) = (16/25)^{1/5}c^{4/5}v_m^{1/5} against V_s = 0.6802(2E/(dρ^{3/2}(1−ν²)))^{1/3}F_m^{1/6}
    (Daraio et al. 2006), with F_m = K_H(dξ_m)^{3/2} and ξ_m = v_m/V_s."""
    law = colsim.get_law("hertz")
    rho = M / (math.pi * D**3 / 6)
    v = np.array([0.01, 0.3, 3.0])
    values = {"youngs_modulus": np.full(3, E), "poisson_ratio": np.full(3, NU)}
    speed = law.wave_speed(values, ContactGeometry("pair", np.full(3, D), np.full(3, M)), v)
    force = hertz_stiffness(E, NU, D) * (D * v / speed) ** 1.5
    literature = 0.6802 * (2 * E / (D * rho**1.5 * (1 - NU**2))) ** (1 / 3) * force ** (1 / 6)
    np.testing.assert_allclose(speed, literature, rtol=1e-3)
    assert 550 < speed[1] < 700  # Falcon et al.'s 557–628 m/s are of this order
    # the analysis' force form: the plugin's theory at F_m (via its static_overlap and v = Vξ)
    model = build_model(wave_scene(builtin_scene(WAVE_SCENE), laws=["hertz"], strengths=[0.1]))
    np.testing.assert_allclose(theory_speed_force(model, 0, force), literature, rtol=1e-3)
    np.testing.assert_allclose(theory_speed_force(model, 0, force), speed, rtol=1e-10)


def test_amplitude_is_read_at_mid_chain_and_the_contact_peak_checked_against_the_pulse():
    assert [mid_chain(n) for n in (4, 5, 40, 41)] == [1, 2, 19, 20]
    front = np.arange(8.0)  # the front reaches sphere k at t = k; the pulse arrives half a sphere earlier
    arrival = front - 0.5
    assert contact_is_leading(3.2, arrival, front, 3)  # between the arrival at sphere 3 and the front at sphere 5
    assert not contact_is_leading(5.5, arrival, front, 3) and not contact_is_leading(2.0, arrival, front, 3)
    assert default_spheres(40) == (1, 20, 40) and default_spheres(41) == (1, 21, 41) and default_spheres(4) == (1, 2, 4)
    scene = builtin_scene(WAVE_SCENE)
    assert wave_scene(scene).record.spheres == (1, 20, 40) and wave_scene(scene, spheres=[40, 3]).record.spheres == (3, 40)
    assert {"sphere_position", "sphere_velocity", "sphere_force"} <= set(wave_scene(scene).record.series)


def test_the_wave_experiment_refuses_scenes_it_does_not_fit(tmp_path, capsys):
    scene = builtin_scene(WAVE_SCENE)
    with pytest.raises(SceneError, match="gravity.g = 9.81"):
        wave_scene(scene.with_value("gravity.g", 9.81))
    with pytest.raises(SceneError, match="sweep.'contact.restitution'"):
        wave_scene(scene.with_value("sweep.contact.restitution", [0.9, 0.95]))
    result = colsim_cli(capsys, "wave", write_scene(tmp_path))
    assert result.code == 2 and "gravity.g = 9.81" in result.err and "Traceback" not in result.err
    with pytest.raises(SceneError, match="record.spheres"):
        wave_scene(scene, spheres=[1, 41])
    for bad in ("0,20", "1,41", "x"):
        result = colsim_cli(capsys, "wave", "--spheres", bad, "--device", "cpu")
        assert result.code == 2 and "--spheres" in result.err and "Traceback" not in result.err, bad
    with pytest.raises(SceneError, match=r"--strength = 0.0: a tap amplitude a/d > 0"):
        wave_scene(scene, strengths=[0.0, 0.5])
    with pytest.raises(SceneError, match=r"floor.amplitude = 0.0: a tap amplitude a/d > 0"):
        wave_scene(scene.with_value("sweep.floor.amplitude", [0.0, 0.5]))
    result = colsim_cli(capsys, "wave", "--strength", "0", "--device", "cpu")
    assert result.code == 2 and "--strength = 0.0" in result.err and "Traceback" not in result.err
    hertz_only = wave_scene(scene, laws=["hertz"], strengths=[0.1])
    assert hertz_only.column_count == 1 and dict(hertz_only.contact.parameters) == {"youngs_modulus": E, "poisson_ratio": NU}


def test_wave_plots_from_the_results_file_and_say_what_other_files_lack(wave, tmp_path, capsys):
    image = tmp_path / "speed.png"
    assert colsim_cli(capsys, "plot", wave.output, "--kind", "wave-speed", "--columns", "0-3", "-o", image).code == 0
    assert image.read_bytes().startswith(PNG)
    tiny = tmp_path / "tiny.h5"
    assert colsim_cli(capsys, "run", write_scene(tmp_path), "-o", tiny, "--quiet").code == 0
    result = colsim_cli(capsys, "plot", tiny, "--kind", "wave-force")
    assert result.code == 2 and "needs arrival_time" in result.err and "colsim wave" in result.err
    force = tmp_path / "force.png"
    assert colsim_cli(capsys, "plot", wave.output, "--kind", "wave-force", "--columns", "4-7", "-o", force).code == 0
    assert force.read_bytes().startswith(PNG)


def test_every_panel_of_the_wave_force_figure_has_its_time_axis_labelled(wave):
    """The panels do not share their time range, so each needs its own x label (the top one had none)."""
    from matplotlib.figure import Figure

    from colsim.io.results_file import read_results
    from colsim.plots.wave import draw_force_vs_time

    results = read_results(wave.output)
    figure = Figure()
    draw_force_vs_time(figure, results, list(range(results.column_count)))
    assert len(figure.axes) >= 2 and all(ax.get_xlabel() == "time t [ms]" for ax in figure.axes)


def test_a_run_too_short_for_the_chain_says_how_far_the_front_got_and_how_long_would_cover_it(tmp_path):
    """At 0.8 ms the bilinear front (94.66 m/s) has crossed about 9 of 40 spheres, short of the middle
    half (spheres 11–30): its column speed is NaN, not a crash, and the warning's duration, run
    again, brings the front to the top sphere of every column."""
    import re

    for name in ("short", "again"):
        (tmp_path / name).mkdir()
    short = run_command(tmp_path / "short", "wave", "--set", "run.duration=8e-4")
    assert short.code == 0 and "Traceback" not in short.err, short.err
    bilinear = _columns(short, "walton_braun")
    assert all(c["speed"] is None and not c["arrived"] and 1 <= c["reached"] < 11 for c in bilinear), bilinear
    assert all(c["reached_time"] <= 8e-4 for c in bilinear)
    assert all(p.with_name(f"{p.stem}_{kind}.png").read_bytes().startswith(PNG) for p in (short.output,)
               for kind in ("wave-speed", "wave-strength", "wave-force"))
    match = re.search(r"--set run\.duration=([0-9.e+-]+) covers the chain", short.err)
    assert match and "did not reach the top sphere" in short.err, short.err
    needed = float(match.group(1))
    crossing = 40 * D / (D * math.sqrt(K1 / M))  # the linear chain's front over 40 spheres [s]
    assert crossing < needed < 2.5 * crossing
    again = run_command(tmp_path / "again", "wave", "--set", f"run.duration={needed}")
    assert again.code == 0 and all(c["arrived"] for c in again.data["columns"]), again.err
    assert "did not reach" not in again.err
    assert all(c["speed"] is not None for c in again.data["columns"])
