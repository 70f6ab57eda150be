"""The model of the run that wrote a results file (for figures that need per-column physics)."""

from __future__ import annotations

from ..io.results_file import ResultsFile
from ..engine.model import Model, build_model
from ..contact.registry import load_plugin
from ..scene.scene import Scene

__all__ = ["results_model"]


def results_model(results: ResultsFile) -> Model:
    """Rebuild the model from the file's resolved scene (loading the plugin files the run used)."""
    for path in results.attrs.get("plugins", []) or []:
        load_plugin(path)
    return build_model(Scene.from_dict(results.scene_dict(), name=results.scene_name))
