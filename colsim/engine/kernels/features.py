"""What a scene needs compiled into its kernel — and nothing more.

:class:`KernelFeatures` is the cache key of the kernel factory: law set, precision, largest N,
whether gravity acts, how the floor moves, which series and accumulators are recorded and which
per-step bookkeeping (overlap maxima, collision counting, wave arrival, ...) runs.  A scene that
uses no gravity and a fixed floor gets a kernel without either; a diagnostic nobody asked for
costs nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ...diagnostics import PARTICLE_SUMMARIES, SERIES, SUMMARIES, series_base

__all__ = ["KernelFeatures", "accumulator_slots", "STEP_FEATURES", "UNROLL_PARTICLES_MAX"]

UNROLL_PARTICLES_MAX = 48
"""Columns of up to this many spheres get kernels with unrolled particle loops: per-thread state
stays in registers, which is several times faster; longer columns loop at run time."""

STEP_FEATURES = ("overlap", "collisions", "floor_peak", "momentum_peak", "energy", "wave")
"""Per-step bookkeeping a diagnostic may need (see :mod:`colsim.diagnostics`)."""

# Accumulators (one float64 per column each) behind each summary.
_SUMMARY_ACCUMULATORS: dict[str, tuple[str, ...]] = {
    "stopping_time": ("ke_max", "ke_last_above", "ke_last"),
    "residual_energy": ("ke_max", "ke_last"),
    "stopping_time_fragile": ("ke_max", "ke_last"),
    "stopping_time_combined": ("ke_max", "ke_last_above", "collisions", "last_separation"),
    "kinetic_energy_max": ("ke_max",),
    "collision_plateau_time": ("collisions", "last_separation"),
    "collisions": ("collisions",),
    "max_overlap": ("overlap_max",),
    "overlap_flagged": ("overlap_max",),
    "mass_center_max": ("mc_max",),
    "mass_center_rise_max": ("mc_tap", "mc_rise_max"),
    "free_space_max": ("free_space_max",),
    "height_max": ("free_space_max",),
    "scaled_energy_max": ("scaled_max",),
    "mass_center_std": ("mc_count", "mc_mean", "mc_m2"),
    "floor_force_max": ("floor_force_max", "floor_force_max_time"),
    "floor_force_max_time": ("floor_force_max", "floor_force_max_time"),
    "floor_contact_end": ("floor_contact_end",),
    "restitution_effective": ("momentum_max", "momentum_max_v2"),
    "floor_work": ("floor_work",),
    "energy_dissipated": ("floor_work", "contact_work", "work_origin", "elastic_start", "elastic_last"),
    "energy_balance_error": ("floor_work", "contact_work", "work_origin", "mech_start", "mech_last"),
    "nonfinite": (),
    "force_negative": (),
    "frozen_time": (),
    "rest_time": (),
    "dt_unstable": (),
}
_SERIES_ACCUMULATORS: dict[str, tuple[str, ...]] = {
    "max_overlap": ("overlap_max",),
    "collisions": ("collisions",),
    "floor_work": ("floor_work",),
    "contact_work": ("floor_work", "contact_work", "work_origin"),
}
_ALWAYS = ("status", "frozen_time")

ACCUMULATOR_INITIAL: dict[str, float] = {
    "ke_last_above": float("-inf"),
    "mc_tap": float("nan"),
    "mc_max": float("-inf"),
    "mc_rise_max": float("-inf"),
    "free_space_max": float("-inf"),
    "scaled_max": float("-inf"),
    "floor_force_max": float("-inf"),
    "floor_force_max_time": float("nan"),
    "floor_contact_end": float("nan"),
    "momentum_max": float("-inf"),
    "frozen_time": float("nan"),
    "rest_time": float("nan"),
    "last_separation": float("nan"),
    "elastic_start": float("nan"),
    "mech_start": float("nan"),
    "work_origin": float("nan"),
}
"""Accumulators that do not start at 0."""


def accumulator_slots(series: tuple[str, ...], summaries: tuple[str, ...], poincare: bool, rest: bool = False) -> tuple[str, ...]:
    """The ordered accumulator slots a set of requests needs."""
    slots: list[str] = list(_ALWAYS)
    for name in summaries:
        slots.extend(_SUMMARY_ACCUMULATORS.get(name, ()))
    for name in series:
        slots.extend(_SERIES_ACCUMULATORS.get(name, ()))
    if poincare:
        slots.append("poincare_next")
    if rest:
        slots.extend(("ke_max", "ke_last_above", "ke_last", "rest_time", "last_separation"))
    return tuple(dict.fromkeys(slots))


@dataclass(frozen=True)
class KernelFeatures:
    """The compile-time description of a chunk kernel (the factory's cache key).

    Attributes:
        precision: ``"float32"`` or ``"float64"`` (state and contact arithmetic).
        laws: the contact laws the kernel can evaluate (a column picks one by index).
        particle_max: the largest N of any column (size of per-thread arrays).
        history_size: history slots per contact (largest over the laws).
        coefficient_count: law coefficients per contact kind (largest over the laws).
        gravity: some column has g > 0.
        floor: ``"fixed"``, ``"half_sine"`` or ``"smooth"``.
        integrator: the time integrator.
        series: recorded series, in output order.
        accumulators: per-column accumulator slots, in storage order.
        steps: per-step bookkeeping switched on (subset of :data:`STEP_FEATURES`).
        poincare_phases: number of Poincaré phases sampled per tap (0: none).
        uniform_particles: every column has ``particle_max`` spheres (no per-sphere guards).
        rest: columns are frozen once at rest (they then only re-record their frozen state).
        kernel: ``"thread"`` (one thread per column, :mod:`colsim.engine.kernels.thread`) or ``"lanes"`` (one
            block of threads per column, one lane per sphere, :mod:`colsim.engine.kernels.lanes`).
    """

    precision: str
    laws: tuple[Any, ...]
    particle_max: int
    history_size: int
    coefficient_count: int
    gravity: bool
    floor: str
    integrator: str
    series: tuple[str, ...]
    accumulators: tuple[str, ...]
    steps: frozenset[str]
    poincare_phases: int
    uniform_particles: bool = True
    rest: bool = False
    kernel: str = "thread"

    @property
    def unrolled(self) -> bool:
        """Particle loops are unrolled at compile time (state then lives in registers)."""
        return self.particle_max <= UNROLL_PARTICLES_MAX

    @classmethod
    def for_requests(cls, *, precision: str, laws: tuple[Any, ...], particle_max: int, gravity: bool, floor: str, integrator: str,
                     series: tuple[str, ...], summaries: tuple[str, ...], poincare_phases: int, uniform_particles: bool = True,
                     rest: bool = False) -> "KernelFeatures":
        """Derive the features from what a run records."""
        steps: set[str] = set()
        for name in series:
            steps |= SERIES[series_base(name)].needs
        for name in summaries:
            steps |= (SUMMARIES.get(name) or PARTICLE_SUMMARIES[name]).needs
        return cls(
            precision=precision,
            laws=laws,
            particle_max=particle_max,
            history_size=max([law.history_size for law in laws] + [1]),
            coefficient_count=max([law.coefficient_count for law in laws] + [1]),
            gravity=gravity,
            floor=floor,
            integrator=integrator,
            series=series,
            accumulators=accumulator_slots(series, summaries, poincare_phases > 0, rest),
            steps=frozenset(steps),
            poincare_phases=poincare_phases,
            uniform_particles=uniform_particles,
            rest=rest,
        )

    def slot(self, name: str) -> int:
        """Index of an accumulator slot, -1 if the kernel does not keep it."""
        return self.accumulators.index(name) if name in self.accumulators else -1

    def key(self) -> str:
        """A readable description of the compiled variant (shown by ``colsim show``)."""
        laws = "+".join(law.name for law in self.laws)
        size = f"N={self.particle_max}" if self.uniform_particles else f"N≤{self.particle_max}"
        parts = [laws, self.precision, size + (" unrolled" if self.unrolled else ""), self.integrator, f"floor={self.floor}", "gravity" if self.gravity else "no-gravity"]
        parts += sorted(self.steps)
        if self.poincare_phases:
            parts.append(f"poincare×{self.poincare_phases}")
        if self.rest:
            parts.append("stop-at-rest")
        parts.append(f"kernel={self.kernel}")
        return " ".join(parts)
