"""Wave arrival along the chain and the speed of a pulse (dissertation §3.2, docs/physics.md §8 "wave arrival").

The device records, per sphere, the arrival t̂_k of the resultant force at ``record.wave_threshold``
(the dissertation's 10⁻⁶ N), the arrival of the main front (``front_time``: |v| reaches
``record.front_velocity``, by default half the driving speed), the leading pulse's peaks of |v|
and of the resultant force, and every contact's peak force, with their times
(:data:`colsim.diagnostics.PARTICLE_SUMMARIES`).  This module turns them into speeds.

Which speed is the chain's?

- v_k^{k+1} = d/(t̂_{k+1} − t̂_k) (3.1) and v₁^N = (N − 1)d/(t̂_N − t̂₁), as the dissertation defines
  them, from either arrival.  The 10⁻⁶ N threshold catches the exponentially small precursor
  that a discrete chain carries ahead of any front (its equations of motion have no finite
  signal speed), so the threshold speed depends on the threshold and the strength and exceeds
  the sound speed of the linear chain.
- The main front is the honest one, but not near the ends: it forms over the first spheres (the
  floor pushes sphere 1 alone at first), and at the free top end a sphere's velocity doubles, so
  the top spheres reach the front threshold early and the upper half looks faster.  The column
  speed reported here is the slope of the front position (k − 1)d against the front time over
  the middle half of the chain (spheres N/4 + 1 … 3N/4), with its 95% interval.  For the
  bilinear chain it still lies about 1% below d√(K₁/m) at N = 40: the front of a linear chain
  spreads as k^{1/3} (Airy), so its half-amplitude point lags ever more behind k = ct.
- The pulse amplitude is the leading pulse's, as the device records it at every sphere (the
  largest |v|, resp. |resultant force|, after the pulse's arrival until the value falls below 0.9
  of it: :data:`~colsim.diagnostics.PARTICLE_SUMMARIES`), read at mid-chain, sphere ⌊(N + 1)/2⌋:
  the peak particle velocity v_m and the peak resultant force; and the peak force F_m of the
  contact just above it (between spheres ⌊(N + 1)/2⌋ and ⌊(N + 1)/2⌋ + 1), which the force form
  of the theory takes.  Later waves (the free-end reflection, the waves a still-pushing floor
  sends after the first) raise a sphere's overall peaks but not these.  The contact peak is the
  contact's largest force over the run; it is checked to come with the leading pulse (between the
  pulse's arrival at mid-chain and the front's arrival a quarter chain higher).

The theory of each law comes from its plugin: ``ContactLaw.wave_speed`` as a function of v_m (the
velocity form), the same theory as a function of F_m (:func:`theory_speed_force`: the contact's
overlap at F_m from the law's ``static_overlap``, the strain ξ_m = δ_m/d and a travelling wave's
v_m = V·ξ_m), and the exponents the law declares; eq. (3.4)'s Hertz-equivalent bilinear
stiffness is :func:`equivalent_stiffness`.  The pure speed and stiffness functions live in
:mod:`colsim.analysis.wave_speeds` and are re-exported here.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..diagnostics import FLAG_SUMMARIES
from ..contact.law import ContactGeometry, declared_exponent
from ..engine.model import Model, law_values
from .comparison import Comparison
from .linear_fit import LinearFit
from .wave_speeds import (DISSERTATION_WAVE, EquivalentStiffness, chain_speed, contact_is_leading, equivalent_stiffness,
                          equivalent_stiffness_report, front_speed, hertz_stiffness, linear_chain_speed, mean_pairwise_speed, mid_chain,
                          middle_half, pairwise_speeds, strength_exponent, upper_half)

__all__ = ["pairwise_speeds", "chain_speed", "middle_half", "upper_half", "front_speed", "mean_pairwise_speed", "mid_chain",
           "contact_is_leading", "strength_exponent", "hertz_stiffness", "equivalent_stiffness", "linear_chain_speed", "WaveColumn", "WaveGroup", "WaveReport",
           "wave_report", "wave_comparison", "DURATION_MARGIN", "theory_speed", "theory_speed_force", "EquivalentStiffness", "equivalent_stiffness_report", "DISSERTATION_WAVE"]


DURATION_MARGIN = 1.25
"""Factor on the extrapolated crossing time in :meth:`WaveReport.duration_needed` (the front's pace
near the floor, where it forms, is not its pace along the chain)."""


@dataclass(frozen=True)
class WaveColumn:
    """What one column's pulse did.

    Attributes:
        column: index in the sweep.  law: contact law.  variant: the law and the swept law
            parameters that tell its columns apart.  strength: tap amplitude a/d [-].
        drive_speed: floor speed aω [m/s].  particles: N.  diameter: d [m].  mass: m [kg].
        sphere: the mid-chain sphere ⌊(N + 1)/2⌋ (1-based) where the amplitude is read.
        pulse_velocity: the leading pulse's peak particle velocity v_m there [m/s].
        pulse_force: the leading pulse's peak resultant force on it [N].
        contact_force: peak force F_m of the contact between ``sphere`` and ``sphere`` + 1 [N].
        pulse_velocity_range, contact_force_range: (smallest, largest) v_m [m/s] and F_m [N] over
            the middle half, where the column speed is measured (a pulse that still grows or
            decays along the chain spans a range).
        contact_leading: the contact's peak came with the leading pulse (see the module docstring).
        speed_threshold: v₁^N from the threshold arrivals [m/s].  speed_front_chain: v₁^N from the
            main front [m/s].  speed_upper: mean v_k^{k+1} of the main front over the upper half.
        speed: the column speed: main front over the middle half [m/s] (fit).
        theory: the law's theoretical speed at ``pulse_velocity`` (velocity form) [m/s] (NaN
            without one).  theory_force: the same theory at ``contact_force`` (force form) [m/s].
        arrived: every sphere saw the main front.  flagged: any of FLAG_SUMMARIES (overlap above 0.02 d, non-finite, pulling force).
        reached: the highest sphere (1-based) the main front reached, 0 for none; reached_time:
            when [s] (NaN for none).
    """

    column: int
    law: str
    variant: str
    strength: float
    drive_speed: float
    particles: int
    diameter: float
    mass: float
    sphere: int
    pulse_velocity: float
    pulse_force: float
    contact_force: float
    pulse_velocity_range: tuple[float, float]
    contact_force_range: tuple[float, float]
    contact_leading: bool
    speed_threshold: float
    speed_front_chain: float
    speed_upper: float
    speed: LinearFit
    theory: float
    theory_force: float
    arrived: bool
    flagged: bool
    reached: int = 0
    reached_time: float = math.nan

    @property
    def ratio(self) -> float:
        """Measured column speed / theory (velocity form)."""
        return self.speed.slope / self.theory if self.theory > 0 else math.nan

    @property
    def ratio_force(self) -> float:
        """Measured column speed / theory (force form)."""
        return self.speed.slope / self.theory_force if self.theory_force > 0 else math.nan

    @property
    def ratio_error(self) -> float:
        """95% half-interval of both ratios, from the column speed's fit [-] (relative)."""
        return self.speed.slope_error / self.speed.slope if self.speed.slope > 0 else math.nan

    def to_json(self) -> dict[str, Any]:
        out = {k: v for k, v in asdict(self).items() if k != "speed"}
        out.update(speed=self.speed.slope, speed_error=self.speed.slope_error, ratio=self.ratio, ratio_force=self.ratio_force,
                   ratio_error=self.ratio * self.ratio_error, ratio_force_error=self.ratio_force * self.ratio_error)
        return _clean(out)


@dataclass(frozen=True)
class WaveGroup:
    """The columns of one law variant across pulse strengths.

    Attributes:
        variant: label (law and distinguishing parameters).  law: contact law.
        columns: their indices.  exponent_velocity, exponent_force, exponent_contact: fits of
            log(speed) against log of the leading pulse's peak particle velocity, its peak
            resultant force and the peak contact force at mid-chain (None with one strength).
        theory_velocity, theory_force: the exponents the law declares (vs v_m, vs F_m; None if it
            declares none).
        spread: (max − min)/mean of the column speeds over the strengths [-].
        ratio_velocity, ratio_force: (smallest, largest) measured/theory over the strengths, the
            theory in its velocity and in its force form (NaN without a theory).
    """

    variant: str
    law: str
    columns: tuple[int, ...]
    exponent_velocity: LinearFit | None
    exponent_force: LinearFit | None
    exponent_contact: LinearFit | None
    theory_velocity: float | None
    theory_force: float | None
    spread: float
    ratio_velocity: tuple[float, float]
    ratio_force: tuple[float, float]

    @property
    def closer_form(self) -> str | None:
        """``"velocity"`` or ``"force"``: the theory form whose ratios stay closer to 1; None for a
        law whose speed does not depend on the strength (both forms are one number) or without a
        theory."""
        if not self.theory_velocity and not self.theory_force:
            return None
        deviation = {form: max(abs(r - 1.0) for r in ratios) for form, ratios in (("velocity", self.ratio_velocity), ("force", self.ratio_force))}
        if not all(math.isfinite(v) for v in deviation.values()):
            return None
        return min(deviation, key=deviation.get)

    def to_json(self) -> dict[str, Any]:
        def exponent(fit: LinearFit | None) -> dict[str, float] | None:
            return None if fit is None else {"value": fit.slope, "error": fit.slope_error, "r_squared": fit.r_squared}

        return _clean({"variant": self.variant, "law": self.law, "columns": list(self.columns), "exponent_velocity": exponent(self.exponent_velocity),
                       "theory_velocity": self.theory_velocity, "exponent_force": exponent(self.exponent_force),
                       "exponent_contact": exponent(self.exponent_contact), "theory_force": self.theory_force, "spread": self.spread,
                       "ratio_velocity": list(self.ratio_velocity), "ratio_force": list(self.ratio_force), "closer_form": self.closer_form})


@dataclass(frozen=True)
class WaveReport:
    """Every column's speeds, each law variant's strength dependence, and the comparison with the
    dissertation when the run has its chain (:func:`wave_comparison`)."""

    columns: tuple[WaveColumn, ...]
    groups: tuple[WaveGroup, ...]
    threshold: float
    comparison: tuple[Comparison, ...] = ()

    def duration_needed(self, margin: float = DURATION_MARGIN) -> float | None:
        """A run.duration [s] long enough for the main front to reach the top sphere of every
        column, from the pace each column's front kept up to the highest sphere it reached
        (``reached_time``/``reached`` per sphere, times N, times ``margin``); None when every front
        arrived or none reached a sphere (nothing to extrapolate)."""
        late = [c for c in self.columns if not c.arrived and c.reached > 0 and math.isfinite(c.reached_time)]
        if not late:
            return None
        return margin * max(c.reached_time / c.reached * c.particles for c in late)

    def to_json(self) -> dict[str, Any]:
        """One record per column, the strength dependence per law variant, the comparison rows."""
        return {"threshold": self.threshold, "columns": [column.to_json() for column in self.columns],
                "strength_dependence": [group.to_json() for group in self.groups],
                "comparison": [_clean(asdict(row)) for row in self.comparison]}


def _clean(value: Any) -> Any:
    """JSON has no NaN: None instead (in nested dicts, lists and tuples too)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def wave_report(model: Model, summary: dict[str, np.ndarray]) -> WaveReport:
    """Speeds of every column of a wave run (see the module docstring), from its model and its
    per-sphere summaries (``arrival_time``, ``front_time``, the leading pulse's peaks, the contacts'
    peaks and their times)."""
    variants = _variants(model)
    columns = []
    for c in range(model.column_count):
        n = int(model.particle_count[c])
        d = float(model.diameter[c])
        front = summary["front_time"][c, :n]
        arrival = summary["arrival_time"][c, :n]
        velocity = summary["pulse_velocity_peak"][c, :n]
        contact = summary["contact_force_peak"][c, :n]
        k = mid_chain(n)
        first, last = middle_half(n)
        flagged = any(name in summary and summary[name][c] > 0 for name in FLAG_SUMMARIES)
        reached = int(np.flatnonzero(np.isfinite(front))[-1]) + 1 if np.isfinite(front).any() else 0
        columns.append(WaveColumn(
            column=c, law=model.laws[model.law_pair[c]].name, variant=variants[c], strength=float(model.floor_amplitude[c] / d),
            drive_speed=float(model.floor_amplitude[c] * model.floor_omega[c]), particles=n, diameter=d, mass=float(model.mass[c]), sphere=k + 1,
            pulse_velocity=float(velocity[k]), pulse_force=float(summary["pulse_force_peak"][c, k]), contact_force=float(contact[k + 1]),
            pulse_velocity_range=_range(velocity[first:last + 1]), contact_force_range=_range(contact[first + 1:last + 2]),
            contact_leading=contact_is_leading(float(summary["contact_force_peak_time"][c, k + 1]), arrival, front, k),
            speed_threshold=chain_speed(arrival, d), speed_front_chain=chain_speed(front, d), speed_upper=mean_pairwise_speed(front, d, upper_half(n)),
            speed=front_speed(front, d, middle_half(n)), theory=float(theory_speed(model, c, velocity[k])),
            theory_force=float(theory_speed_force(model, c, contact[k + 1])), arrived=bool(np.all(np.isfinite(front))), flagged=flagged,
            reached=reached, reached_time=float(front[reached - 1]) if reached else math.nan))
    groups = []
    for variant in dict.fromkeys(variants):
        members = [col for col in columns if col.variant == variant]
        law, values, _ = _law_at(model, members[0].column)
        speed = np.array([col.speed.slope for col in members])
        theory_velocity, theory_force = (_exponent_of(law.wave_speed_velocity_exponent, values),
                                         _exponent_of(law.wave_speed_exponent, values))
        groups.append(WaveGroup(variant=variant, law=law.name, columns=tuple(col.column for col in members),
                                exponent_velocity=strength_exponent([col.pulse_velocity for col in members], speed),
                                exponent_force=strength_exponent([col.pulse_force for col in members], speed),
                                exponent_contact=strength_exponent([col.contact_force for col in members], speed),
                                theory_velocity=theory_velocity, theory_force=theory_force,
                                spread=float(np.ptp(speed) / np.mean(speed)),
                                ratio_velocity=_range([col.ratio for col in members]), ratio_force=_range([col.ratio_force for col in members])))
    threshold = model.scene.record.wave_threshold
    return WaveReport(columns=tuple(columns), groups=tuple(groups), threshold=threshold, comparison=wave_comparison(tuple(columns), threshold))


def _exponent_of(exponent: Any, values: dict[str, np.ndarray]) -> float | None:
    """The declared exponent at one column's law values (a law may declare it per column)."""
    per_column = declared_exponent(exponent, values)
    return None if per_column is None else float(per_column[0])


def _range(values: Any) -> tuple[float, float]:
    """(smallest, largest) of the finite values; NaNs if there are none."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return (float(values.min()), float(values.max())) if values.size else (math.nan, math.nan)


def wave_comparison(columns: tuple[WaveColumn, ...], threshold: float) -> tuple[Comparison, ...]:
    """Rows comparing with §3.2 for the columns of the dissertation's chain (N = 40, d = 8 mm,
    m = 2 g; none if the run has none): its bilinear column (theory 94.66 m/s, i.e. K₁ = 2.8e5 N/m) at
    the tap closest to a/d = 0.5, and the Hertz columns against Falcon et al.'s measured speeds."""
    ref = DISSERTATION_WAVE
    chain = [c for c in columns if c.particles == ref["particles"] and math.isclose(c.diameter, ref["diameter"]) and math.isclose(c.mass, ref["mass"])]
    rows = []
    bilinear = [c for c in chain if c.law == "walton_braun" and abs(c.theory / ref["theory"] - 1.0) < 1e-3]
    if bilinear:
        c = min(bilinear, key=lambda c: abs(c.strength - ref["strength"]))
        where = f"bilinear, a/d = {c.strength:g}"
        rows += [
            Comparison(f"v₁^N, {threshold:g} N threshold (3.1), {where}", "m/s", ref["speed"], c.speed_threshold, c.theory,
                       f"the dissertation's definition: here it catches the precursor a discrete chain carries ahead of the front "
                       f"({c.speed_threshold / c.theory:.2f}× d√(K₁/m); docs/physics.md §8: ≈120 m/s in three peer DEM codes)"),
            Comparison(f"v₁^N, main front, {where}", "m/s", ref["speed"], c.speed_front_chain, c.theory,
                       f"the dissertation's {ref['speed']:g} m/s is {ref['speed'] / c.speed_front_chain:.4f}× this: it matches the main front, "
                       "not the threshold it states"),
            Comparison(f"column speed (main front, middle half), {where}", "m/s", ref["speed"], c.speed.slope, c.theory,
                       f"{c.ratio:.4f}× d√(K₁/m): a linear chain's front spreads (Airy) and its half-amplitude point falls behind"),
        ]
    hertz = sorted((c for c in chain if c.law == "hertz"), key=lambda c: c.strength)
    if hertz:
        lo, hi = ref["speed_falcon"]
        rows.append(Comparison(f"Hertz column speed, a/d = {hertz[0].strength:g} … {hertz[-1].strength:g}", "m/s", math.nan, hertz[-1].speed.slope,
                               hertz[-1].theory, f"{hertz[0].speed.slope:.4g} … {hertz[-1].speed.slope:.4g} m/s over these taps; Falcon et al. "
                               f"measured {lo:g}–{hi:g} m/s in dropped columns of such beads (the dissertation's bilinear chain: {ref['speed']:g} m/s); "
                               f"theory: the velocity form at v_m, the force form at F_m gives {hertz[-1].theory_force:.4g} m/s"))
    return tuple(rows)


def _law_at(model: Model, column: int) -> tuple[Any, dict[str, np.ndarray], ContactGeometry]:
    """``column``'s law, its parameter values and the pair contact's geometry (arrays of one)."""
    law = model.laws[model.law_pair[column]]
    mask = np.arange(model.column_count) == column
    table = model.table
    return law, law_values(model.scene, table, law, "pair", mask), ContactGeometry("pair", model.diameter[mask], model.mass[mask])


def theory_speed(model: Model, column: int, peak_velocity: np.ndarray) -> np.ndarray:
    """The theoretical speed [m/s] of ``column``'s law (``ContactLaw.wave_speed``) at the peak
    particle velocities ``peak_velocity`` [m/s] (any shape); NaN where the law has none."""
    law, values, geometry = _law_at(model, column)
    peak_velocity = np.asarray(peak_velocity, dtype=float)
    if law.wave_speed is None:
        return np.full(peak_velocity.shape, math.nan)
    speed = np.asarray(law.wave_speed(values, geometry, peak_velocity), dtype=float)
    return np.broadcast_to(speed, np.broadcast_shapes(speed.shape, peak_velocity.shape)).reshape(peak_velocity.shape)


FORCE_FORM_ITERATIONS = 200
"""Fixed-point steps of :func:`theory_speed_force` at most (each shrinks the error by the factor
q of speed ∝ v_m^q: 1/5 for Hertz)."""


def theory_speed_force(model: Model, column: int, peak_force: np.ndarray) -> np.ndarray:
    """The same theory as :func:`theory_speed` in its force form [m/s]: at the peak contact
    forces ``peak_force`` F_m [N] (any shape).

    The contact's overlap at F_m is δ_m = ``static_overlap``(F_m) (the loading branch), its strain
    ξ_m = δ_m/d, and in a travelling wave the particle velocity is v = V·ξ, so V solves
    V = wave_speed(V·ξ_m) — solved by fixed-point iteration, which converges for speed ∝ v_m^q with
    q < 1.  For Hertz this is V = 0.6802(2E/(dρ^{3/2}(1 − ν²)))^{1/3}F_m^{1/6} (Daraio et al. 2006).
    NaN where the law has no ``wave_speed`` or no ``static_overlap``, or the iteration does not
    settle."""
    law, values, geometry = _law_at(model, column)
    force = np.asarray(peak_force, dtype=float)
    if law.wave_speed is None or law.static_overlap is None:
        return np.full(force.shape, math.nan)
    flat = force.reshape(-1)

    def speed_at(velocity: np.ndarray) -> np.ndarray:
        return np.broadcast_to(np.asarray(law.wave_speed(values, geometry, velocity), dtype=float), velocity.shape)

    with np.errstate(invalid="ignore", divide="ignore"):
        strain = np.broadcast_to(np.asarray(law.static_overlap(values, geometry, flat), dtype=float), flat.shape) / geometry.diameter
        speed = speed_at(np.ones_like(flat))
        for _ in range(FORCE_FORM_ITERATIONS):
            following = speed_at(strain * speed)
            settled = np.isclose(following, speed, rtol=1e-13, atol=0.0)
            speed = following
            if np.all(settled | ~np.isfinite(speed)):
                break
        else:
            speed = np.where(settled, speed, math.nan)
    return np.where((flat > 0) & np.isfinite(flat), speed, math.nan).reshape(force.shape)


def _variants(model: Model) -> list[str]:
    """Per column, its law's name and the swept law parameters that differ between its columns."""
    table = model.table
    labels = []
    for c in range(model.column_count):
        law = model.laws[model.law_pair[c]]
        mask = model.law_pair == model.law_pair[c]
        parts = []
        for spec in law.parameters:
            path = f"contact.{spec.name}"
            if table.is_swept(path) and len(set(table.values(path)[mask].tolist())) > 1:
                value = table.values(path)[c]
                parts.append(f"{spec.name} = {value:.4g} {spec.unit}".rstrip() if spec.numeric else f"{spec.name} = {value}")
        labels.append(f"{law.name} ({', '.join(parts)})" if parts else law.name)
    return labels
