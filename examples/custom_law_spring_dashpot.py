"""A custom contact law written only against colsim's public plugin API.

Linear spring–dashpot (Cundall & Strack 1979): F = kδ + cδ̇ while the spheres overlap, with the
damping matched to a target restitution e: for a linear oscillator of effective mass m*,
e = exp(−ζπ/√(1 − ζ²)), so ζ = −ln e / √(π² + ln² e) and c = 2ζ√(m* k).  The force is not clipped
at zero, which is what makes the restitution exactly e (a clipped dashpot returns slightly more).

Use it with ``colsim.load_plugin("examples/custom_law_spring_dashpot.py")`` or
``colsim run --plugin examples/custom_law_spring_dashpot.py scene.toml`` and ``law = "spring_dashpot"``.
"""

from typing import Any

import numpy as np
import warp as wp

import colsim


@wp.func
def spring_dashpot_force(overlap: Any, overlap_rate: Any, history: Any, coefficients: Any):
    """F = kδ + cδ̇ [N] while δ > 0; coefficients: k [N/m], c [N s/m]."""
    force = type(overlap)(0.0)
    if overlap > type(overlap)(0.0):
        force = coefficients[0] * overlap + coefficients[1] * overlap_rate
    return force, history


@wp.func
def spring_dashpot_energy(overlap: Any, history: Any, coefficients: Any):
    """½kδ² [J]."""
    energy = type(overlap)(0.0)
    if overlap > type(overlap)(0.0):
        energy = type(overlap)(0.5) * coefficients[0] * overlap * overlap
    return energy


def damping_ratio(restitution):
    """ζ for a restitution e of the linear spring–dashpot oscillator."""
    log_e = np.log(restitution)
    return -log_e / np.sqrt(np.pi**2 + log_e**2)


def coefficients(values, geometry):
    k = values["stiffness"]
    c = 2.0 * damping_ratio(values["restitution"]) * np.sqrt(geometry.mass_effective * k)
    return k, c


def half_period(values, geometry, speed, load):
    """π/ω_d with ω_d = √(k/m*)·√(1 − ζ²)."""
    zeta = damping_ratio(values["restitution"])
    return np.pi / (np.sqrt(values["stiffness"] / geometry.mass_effective) * np.sqrt(1.0 - zeta**2))


def restitution(values):
    return values["restitution"]


LAW = colsim.ContactLaw(
    name="spring_dashpot",
    description="linear spring–dashpot, damping matched to a restitution (Cundall & Strack 1979)",
    parameters=(
        colsim.Field("stiffness", "float", 2.8e5, "N/m", "spring stiffness k", minimum=0.0, min_inclusive=False),
        colsim.Field("restitution", "float", 0.9, "-", "target coefficient of restitution e", minimum=0.0, maximum=1.0, min_inclusive=False),
    ),
    force=spring_dashpot_force,
    energy=spring_dashpot_energy,
    coefficients=coefficients,
    coefficient_count=2,
    history_size=0,
    half_period=half_period,
    restitution=restitution,
    attractive=True,  # the unclipped dashpot pulls briefly at the end of a contact
    rests=True,  # the dashpot damps every oscillation: a column that looks at rest stays at rest (run.stop_at_rest = "auto" freezes it)
    reference="P. A. Cundall and O. D. L. Strack, Géotechnique 29, 47 (1979)",
)


@colsim.hookimpl
def colsim_register_contact_laws(register):
    register(LAW)
