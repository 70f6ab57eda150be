"""Plot keys and the envelope, without drawing: colours follow the sweep, peaks survive."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from colsim.io.results_file import ResultsFile
from colsim.plots.keys import column_key
from colsim.plots.series import envelope


def _results(columns: dict[str, np.ndarray]) -> ResultsFile:
    count = len(next(iter(columns.values())))
    return ResultsFile(path=Path("x.h5"), attrs={}, scene_given="", scene_resolved="", columns={**columns, "dt": np.full(count, 1e-6)},
                       time=np.zeros(1), series_names=(), summary={}, poincare={}, units={"floor.frequency": "Hz", "contact.law": ""})


def test_many_columns_get_a_colour_bar_and_line_styles_for_a_category():
    law = np.array(["walton_braun", "hertz"] * 6, dtype=object)
    frequency = np.repeat(np.arange(5.0, 11.0), 2)
    key = column_key(_results({"contact.law": law, "floor.frequency": frequency}), range(12))
    assert key.labels is None and key.colorbar[1] == "tap frequency f [Hz]\n(floor.frequency)"
    assert key.styles == ["-", "--"] * 6
    assert key.colors[0] == key.colors[1] != key.colors[2]  # same frequency, same colour
    assert key.note == ("colour: tap frequency f (floor.frequency); "
                        "line style: contact law (contact.law: walton_braun solid, hertz dashed)")


def test_a_few_columns_get_a_legend_naming_what_varies():
    key = column_key(_results({"floor.frequency": np.array([5.0, 5.0, 7.5]), "column.particles": np.array([10, 20, 20])}), [0, 1, 2])
    assert key.colorbar is None
    assert key.labels == ["tap frequency f = 5, spheres N = 10", "tap frequency f = 5, spheres N = 20",
                          "tap frequency f = 7.5, spheres N = 20"]
    assert key.styles == ["-", "--", "--"], "the second parameter is told apart by line style"
    assert column_key(_results({"floor.frequency": np.array([5.0, 6.0])}), [1]).labels is None  # one column: no legend


def test_envelope_keeps_every_peak():
    time = np.arange(100_000) * 1e-5
    values = np.zeros_like(time)
    values[[123, 50_001, 99_998]] = [5.0, -3.0, 7.0]
    t, y = envelope(time, values, points=1000)
    assert len(y) == 1000 and y.max() == 7.0 and y.min() == -3.0 and np.count_nonzero(y) == 3
    assert np.all(np.diff(t) >= 0)
    np.testing.assert_array_equal(envelope(time[:10], values[:10])[1], values[:10])  # short series are drawn as they are


def test_a_two_parameter_sweep_is_coloured_by_one_and_styled_by_the_other():
    """Eight columns, a/d × e: before, eight legend entries in two colours (a/d only)."""
    amplitude = np.repeat([0.25, 0.5, 0.75, 1.0], 2)
    restitution = np.tile([0.8, 0.9], 4)
    key = column_key(_results({"floor.amplitude": amplitude, "contact.restitution": restitution}), range(8))
    pairs = set(zip(map(tuple, key.colors), key.styles))
    assert len(pairs) == 8, "every column drawn differently"
    assert len(set(key.styles)) == 2 and len(set(map(tuple, key.colors))) == 4
    assert "colour: tap amplitude a/d (floor.amplitude)" in key.note and "line style: restitution e (contact.restitution" in key.note


def test_a_third_parameter_is_named_as_not_shown():
    n = np.repeat([10, 20], 4)
    key = column_key(_results({"floor.amplitude": np.tile([0.25, 0.5], 4), "contact.restitution": np.tile(np.repeat([0.8, 0.9], 2), 2),
                               "column.diameter": np.arange(8) * 1e-3 + 0.01, "column.particles": n}), range(8))
    assert "also varying, not shown" in key.note


def test_physical_labels_carry_units_and_the_path_is_kept():
    from colsim.plots.keys import quantity_label

    assert quantity_label("floor.amplitude", "d") == "tap amplitude a/d"
    assert quantity_label("floor.relaxation", "s") == "rest after a tap t_r [s]"
    assert quantity_label("contact.restitution", "-") == "restitution e"
    assert quantity_label("some.other", "m") == "some.other [m]"


def _pareto_record(times_per_curve):
    observables = [{"name": "max_overlap", "reference_uncertainty": None}]
    runs = []
    for (precision, integrator), times in times_per_curve.items():
        for n, wall in zip((5, 10, 20, 50, 100, 200, 400), times):
            runs.append({"precision": precision, "integrator": integrator, "substeps": n, "wall_time": wall,
                         "error_max": {"max_overlap": 1.0 / n**2}})
    return {"observables": observables, "runs": runs, "machine": {"device": "cpu", "card": "-"}, "scene": {"name": "x"}}


def test_pareto_wall_time_axis_has_tick_labels_and_point_labels_do_not_overlap():
    from colsim.plots.pareto import pareto_figure

    times = np.array([0.12, 0.13, 0.14, 0.16, 0.19, 0.24, 0.33])  # less than a decade: no power of ten inside
    record = _pareto_record({("float64", "leapfrog"): times, ("float64", "velocity_verlet"): times * 1.01,
                             ("float32", "leapfrog"): times * 0.99, ("float32", "velocity_verlet"): times * 1.02})
    figure = pareto_figure(record)
    figure.canvas.draw()
    ax = figure.axes[0]
    labels = [t.get_text() for t in ax.get_xticklabels() if t.get_text() and ax.get_xlim()[0] <= t.get_position()[0] <= ax.get_xlim()[1]]
    assert labels, "the wall-time axis names its ticks"
    boxes = [text.get_window_extent() for text in ax.texts]
    assert boxes, "points are labelled with n"
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            assert not a.overlaps(b), "two point labels overlap"
