"""Shared fixtures: the devices present, small scene builders."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

import colsim

wp.config.quiet = True
wp.init()

DEVICES = ["cpu"] + [f"cuda:{i}" for i in range(wp.get_cuda_device_count())]


@pytest.fixture(params=DEVICES)
def device(request) -> str:
    """Every device present: the CPU, and each CUDA GPU when there is one."""
    return request.param


def scene(**sections) -> colsim.Scene:
    """A scene from keyword sections, e.g. ``scene(column={"particles": 2}, gravity={"g": 0})``."""
    return colsim.Scene.from_dict(sections)


def sphere_mass(diameter: float, density: float) -> float:
    return density * np.pi * diameter**3 / 6.0


@pytest.fixture
def spring_dashpot() -> colsim.ContactLaw:
    """The example plugin's damped linear spring (``examples/custom_law_spring_dashpot.py``), loaded."""
    from pathlib import Path

    colsim.load_plugin(Path(__file__).resolve().parents[1] / "examples" / "custom_law_spring_dashpot.py")
    return colsim.get_law("spring_dashpot")
