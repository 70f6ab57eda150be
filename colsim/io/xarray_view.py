"""A results file as an :class:`xarray.Dataset`: the way scientific Python slices a sweep.

:func:`open_results` reads a results file (with h5py, as :func:`colsim.io.read_results` does)
and labels every array:

- dimensions ``column`` (one per column of the sweep), ``sample`` (the series' sample times,
  coordinate ``time`` [s]), and where the file has them ``sphere`` (per-sphere summaries, 1 = the
  lowest), ``contact`` (per-contact summaries, 0 = the floor, i = spheres i and i + 1) and
  ``tap``/``phase`` (Poincaré samples);
- a summary whose name is also a recorded series (``max_overlap``, ``collisions``) as
  ``<name>_summary``, the series under its own name;
- an ensemble's members (``[ensemble] members`` > 1) along a dimension ``member`` after
  ``column`` (member 0 unperturbed), so ``ds["collisions"].mean("member")`` is the ensemble mean;
- every swept parameter and ``dt`` as coordinates along ``column`` (dotted names such as
  ``floor.amplitude``);
- ``units`` (SI; ``d`` for lengths in sphere diameters, ``-`` for pure numbers) and ``doc`` as
  attributes of every variable and coordinate, the file's provenance and both scene texts as
  attributes of the dataset.

``ds.set_index(column=[...swept paths...]).unstack("column")`` turns a product sweep into one
dimension per swept parameter.  xarray is an optional dependency: ``pip install 'colsim[xarray]'``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..diagnostics import PARTICLE_SUMMARIES, SERIES, SUMMARIES, series_base
from ..engine.ensemble import by_member
from .results_file import read_results

__all__ = ["open_results"]


def _doc(name: str) -> str:
    entry = SERIES.get(series_base(name)) or SUMMARIES.get(name) or PARTICLE_SUMMARIES.get(name)
    return entry.doc if entry is not None else ""


def _attr(value: Any) -> Any:
    """A root attribute in a form every xarray backend keeps (numbers and strings)."""
    if isinstance(value, (bytes, np.bytes_)):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (str, int, float, bool)):
        return value
    return str(value)


def open_results(path: str | Path):
    """The results file at ``path`` as an :class:`xarray.Dataset` (see the module docstring).

    Series [column, sample] and summaries [column] (per sphere [column, sphere], per contact
    [column, contact]) are data variables with their units; swept parameters are coordinates.

    Raises:
        ImportError: xarray is not installed (``pip install 'colsim[xarray]'``).
        SceneError: the file is not a readable colsim results file.
    """
    try:
        import xarray as xr
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError("colsim.open_results needs xarray: pip install 'colsim[xarray]'") from exc

    results = read_results(path)
    units = results.units
    members = max(1, int(results.members))
    runs = len(np.asarray(results.columns["dt"]))
    columns = runs // members
    lead = ("column", "member") if members > 1 else ("column",)

    def by_column(values: np.ndarray) -> np.ndarray:
        """Per-run values (run, …) as (column, member, …) for an ensemble (member fastest)."""
        return by_member(values, members) if members > 1 else np.asarray(values)

    coords: dict[str, Any] = {"time": ("sample", results.time, {"units": "s", "doc": "sample time"}),
                              "sample": ("sample", np.arange(len(results.time)), {"doc": "sample index"}),
                              "column": ("column", np.arange(columns), {"doc": "column index in the sweep"})}
    if members > 1:
        coords["member"] = ("member", np.arange(members), {"doc": "ensemble member (0: unperturbed)"})
    for name, values in results.columns.items():
        doc = "time step" if name == "dt" else f"the scene field {name} per column"
        values = np.asarray(values)[::members]  # the members of a column share its parameters
        coords[name] = ("column", values, {"units": "s" if name == "dt" else units.get(name, ""), "doc": doc})
    data: dict[str, Any] = {}
    for name in results.series_names:
        data[name] = ((*lead, "sample"), by_column(results.series(name)), {"units": units.get(name, ""), "doc": _doc(name)})
    for name, values in results.summary.items():
        values = by_column(values)
        attrs = {"units": units.get(name, ""), "doc": _doc(name)}
        key = f"{name}_summary" if name in data else name  # max_overlap, collisions: a series and a summary of one name
        if values.ndim == len(lead):
            data[key] = (lead, values, attrs)
        else:
            dim = "contact" if name.startswith("contact_") else "sphere"
            data[key] = ((*lead, dim), values, attrs)
    for name, values in results.poincare.items():
        values = by_column(values)
        dims = (*lead, "tap", "phase")[: values.ndim]
        data[name] = (dims, values, {"units": "d", "doc": f"Poincaré samples of {name.removeprefix('poincare_')} at t = (j + phase)T"})
    dataset = xr.Dataset(data_vars=data, coords=coords)
    widths = {dim: dataset.sizes[dim] for dim in ("sphere", "contact") if dim in dataset.sizes}
    if "sphere" in widths:
        dataset = dataset.assign_coords(sphere=("sphere", np.arange(1, widths["sphere"] + 1), {"doc": "sphere, 1 = the lowest"}))
    if "contact" in widths:
        dataset = dataset.assign_coords(contact=("contact", np.arange(widths["contact"]), {"doc": "contact: 0 = the floor, i = spheres i and i + 1"}))
    phases = results.scene_dict().get("record", {}).get("poincare", [])
    if "phase" in dataset.sizes and len(phases) == dataset.sizes["phase"]:
        dataset = dataset.assign_coords(phase=("phase", np.asarray(phases, float), {"units": "-", "doc": "fraction of the tap period T"}))
    dataset.attrs.update({key: _attr(value) for key, value in results.attrs.items()})
    dataset.attrs.update({"scene_given": results.scene_given, "scene_resolved": results.scene_resolved, "source": str(results.path)})
    return dataset
