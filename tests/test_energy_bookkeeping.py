"""The energy and momentum bookkeeping of the one-thread kernel against their definitions.

The contacts' work is formed at the samples from the state (colsim/engine/kernels/sample.py,
``make_contact_work``), not summed step by step; here it is checked against the step-by-step sum
of its definition, W_c = Σₙ dt·[F₀(v_floor − v₀) + Σᵢ Fᵢ(vᵢ₋₁ − vᵢ)] (velocities at the step's
time), rebuilt in NumPy from a run that records every step.  The momentum peak behind the
effective restitution is checked where it used to be ill-defined: without gravity the momentum is
constant once the floor contact ends, and the peak's step must not depend on rounding.
"""

from __future__ import annotations

import numpy as np
import pytest

import colsim

DT = 2.0e-6
"""Time step [s] of the every-step run (record.interval = dt: one sample per step)."""


def drop(particles, g: float, duration: float, precision: str = "float64", integrator: str = "leapfrog", run: dict | None = None,
         **record) -> colsim.Scene:
    """Spheres 8 mm, 2 g, just touching, all falling at 0.316 m/s onto the fixed floor (Walton–Braun, e = 0.95);
    ``run`` adds [run] settings, ``record`` is the [record] table."""
    sweep = {"column.particles": list(particles)} if len(particles) > 1 else {}
    return colsim.Scene.from_dict(dict(
        column={"particles": particles[0], "diameter": 0.008, "mass": 0.002},
        contact={"law": "walton_braun", "k1": 2.8e5, "restitution": 0.95},
        floor={"motion": "fixed"}, gravity={"g": g}, initial={"state": "drop", "velocity": -0.316},
        run={"duration": duration, "precision": precision, "integrator": integrator, "threads": 1, "device": "cpu", **(run or {})},
        record=record, sweep=sweep))


@pytest.mark.parametrize("integrator", ["leapfrog", "velocity_verlet"])
def test_contact_work_is_the_sum_of_every_steps_contact_work(integrator):
    """A 4-sphere drop with gravity, one sample per step: the kernel's contact_work series equals the
    step-by-step sum of F·Δv over every contact, the floor's included (to 1e-9 of its scale)."""
    n = 4
    spheres = list(range(1, n + 1))
    scene = drop([n], 9.81, 4.0e-4, integrator=integrator, run={"dt": DT}, interval=DT, spheres=spheres,
                 series=["floor_force", "contact_work", "floor_work", "sphere_velocity", "sphere_force"])
    result = colsim.simulate(scene, device="cpu")
    s = result.series
    v = np.stack([s[f"sphere_velocity_{k}"][0] for k in spheres])        # (sphere, step): velocities at the step's time
    resultant = np.stack([s[f"sphere_force_{k}"][0] for k in spheres])   # F_i − F_{i+1}
    force = np.zeros((n + 1, v.shape[1]))                                # contact i below sphere i; F_N = 0
    for i in range(n - 1, -1, -1):
        force[i] = resultant[i] + force[i + 1]
    assert np.allclose(force[0], s["floor_force"][0], rtol=1e-12, atol=1e-12 * np.abs(force[0]).max())
    below = np.vstack([np.zeros_like(v[:1]), v[:-1]])                    # the fixed floor's velocity is 0
    per_step = DT * np.sum(force[:n] * (below - v), axis=0)
    expected = np.concatenate([[0.0], np.cumsum(per_step)[:-1]])
    work = s["contact_work"][0]
    scale = np.abs(expected).max()
    assert scale > 1e-4                                                   # the impact did load the contacts
    assert np.max(np.abs(work - expected)) < 1e-9 * scale
    assert np.all(s["floor_work"][0] == 0.0)                              # a fixed floor does no work


def test_contact_work_of_an_elastic_law_is_its_stored_energy():
    """e = 1: everything the contacts absorbed they store or give back, so once the spheres have left
    the floor, energy_dissipated (contact work − Δ elastic energy) is the integrator's energy error
    only: below 1e-3 of the impact's energy at n = 50 steps per contact, and at least 4× smaller at
    n = 200.  The energy balance closes to rounding."""
    impact = 3 * 0.5 * 0.002 * 0.316 ** 2
    dissipated = {}
    for substeps in (50, 200):
        scene = drop([3], 9.81, 1.5e-3, series=["contact_work", "elastic_energy"], summary=["energy_dissipated", "energy_balance_error"],
                     interval=1e-5, run={"substeps": substeps}).with_value("contact.restitution", 1.0)
        result = colsim.simulate(scene, device="cpu")
        assert np.abs(result.series["contact_work"][0]).max() > 0.1 * impact
        assert result.series["elastic_energy"][0][-1] == 0.0                # every contact has let go
        assert abs(result.summary["energy_balance_error"][0]) < 1e-12 * impact
        dissipated[substeps] = abs(result.summary["energy_dissipated"][0])
    assert 0.0 < dissipated[50] < 1e-3 * impact
    assert dissipated[200] < dissipated[50] / 4


def test_effective_restitution_without_gravity_does_not_depend_on_rounding():
    """g = 0: Σv is constant once the floor contact ends while the contacts inside the column still
    trade energy.  The peak is the first step of that plateau, so float32 and float64 give e_eff to
    1e-5; a peak chosen by Σv's rounding along the plateau differed by 4e-4 … 5.5e-4 at N = 7, 16, 20."""
    sizes = [7, 16, 20]
    e = {p: colsim.simulate(drop(sizes, 0.0, 5e-3, precision=p, summary=["restitution_effective"], interval=1e-4),
                            device="cpu").summary["restitution_effective"] for p in ("float64", "float32")}
    assert np.all((e["float64"] > 0.9) & (e["float64"] < 0.95))
    assert np.max(np.abs(e["float64"] - e["float32"])) < 1e-5
