"""Options and argument handling shared by several subcommands (scene, ``--set``, ``--plugin``)."""

from __future__ import annotations

import argparse
import importlib.resources
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import SceneError
from ..contact.registry import load_plugin
from ..scene import Scene
from ..scene.sets import read_scene_table, scene_with_sets

__all__ = ["add_plugin_option", "add_overwrite_option", "scene_inputs", "add_scene_options", "load_plugins", "scene_from_args", "parse_set", "parse_columns", "output_path",
           "write_plots", "DEFAULT_SCENE"]

DEFAULT_SCENE = "scenes/default.toml"
"""The built-in scene ``colsim run`` runs when no scene file is given (package data of colsim)."""


def add_plugin_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--plugin", action="append", default=[], metavar="FILE.py",
                        help="load contact laws from a plugin file (repeatable)")


def add_scene_options(parser: argparse.ArgumentParser, *, optional: bool, default_name: str = "default") -> None:
    """The scene argument, ``--set`` and ``--plugin``."""
    if optional:
        parser.add_argument("scene", nargs="?", metavar="SCENE.toml", help=f"scene file (default: the built-in {default_name} scene)")
    else:
        parser.add_argument("scene", metavar="SCENE.toml", help="scene file")
    parser.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", dest="sets",
                        help="override a scene field, e.g. --set floor.amplitude=0.8 or --set 'sweep.column.particles=[10, 20]'; "
                             "VALUE is read as a TOML value, else as a string (repeatable)")
    add_plugin_option(parser)


def load_plugins(paths: Sequence[str]) -> None:
    """Load every ``--plugin`` file; one that registers no contact law is refused (exit 2): it is
    almost always a missing ``@colsim.hookimpl`` or ``register(LAW)`` (docs/plugins.md)."""
    for path in paths:
        if not load_plugin(path):
            raise SceneError("--plugin", str(path), "a plugin file that registers a contact law: @colsim.hookimpl "
                                                    "def colsim_register_contact_laws(register): register(LAW)")


def add_overwrite_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--overwrite", action="store_true", help="replace an existing results file at the output path")


def scene_inputs(args: argparse.Namespace) -> list[Path]:
    """The files a scene command reads: the scene file and plugin files."""
    return [Path(p) for p in (args.scene, *getattr(args, "plugin", ())) if p]


def scene_from_args(args: argparse.Namespace, *, default: str = DEFAULT_SCENE, laws: Sequence[str] = ()) -> tuple[Scene, str]:
    """The scene the arguments ask for (the built-in ``default``, package data of colsim, when
    none is given), ``--set`` applied as if written in the file (a ``--set contact.law=…`` brings
    the new law's defaults; see :mod:`colsim.scene.sets`), and a phrase saying where it came from.
    ``laws``: more laws whose parameters ``--set`` may set (``colsim wave --law``)."""
    load_plugins(args.plugin)
    if args.scene is None:
        with importlib.resources.as_file(importlib.resources.files("colsim") / default) as path:
            data, text = read_scene_table(path)
        origin = f"the built-in {Path(default).stem} scene ({path})"
        name = Path(default).stem
    else:
        data, text = read_scene_table(args.scene)
        origin = str(args.scene)
        name = Path(args.scene).stem
    sets = [parse_set(item) for item in args.sets]
    return scene_with_sets(data, sets, name=name, source_text=text, laws=laws), origin


def parse_set(text: str) -> tuple[str, Any]:
    """``"floor.amplitude=0.8"`` → ``("floor.amplitude", 0.8)``; the value is TOML, else a string."""
    path, sep, raw = text.partition("=")
    path, raw = path.strip(), raw.strip()
    if not sep or not path:
        raise SceneError("--set", text, "PATH=VALUE, e.g. --set floor.amplitude=0.8")
    try:
        return path, tomllib.loads(f"value = {raw}")["value"]
    except tomllib.TOMLDecodeError:
        return path, raw
    except RecursionError:
        raise SceneError(f"--set {path}", _short(raw), "a value nested less deeply (it exceeds Python's recursion limit)") from None
    except ValueError:
        raise SceneError(f"--set {path}", _short(raw), "a value whose integers have at most 4300 digits (Python's limit)") from None


def _short(text: str) -> str:
    return text if len(text) <= 40 else f"{text[:20]}…({len(text)} characters)"


def parse_columns(text: str | None, count: int) -> list[int]:
    """``"0,2,5-7"`` → ``[0, 2, 5, 6, 7]`` (``None`` or ``"all"``: every column)."""
    if text is None or text.strip() == "all":
        return list(range(count))
    allowed = f"column indices in [0, {count - 1}] as a list with ranges, e.g. 0,2,5-7 (or 'all')"
    out: list[int] = []
    for part in text.split(","):
        lo, dash, hi = part.strip().partition("-")
        try:
            first, last = int(lo), int(hi) if dash else int(lo)
        except ValueError:
            raise SceneError("--columns", text, allowed) from None
        if not 0 <= first <= last < count:
            raise SceneError("--columns", text, allowed)
        out.extend(i for i in range(first, last + 1) if i not in out)
    return out


def output_path(text: str, *, option: str) -> Path:
    """A file path to write, checked before any work is done (:func:`colsim.cli.outputs.output_file`;
    what may be replaced there is :func:`colsim.cli.outputs.check_outputs`)."""
    from .outputs import output_file

    return output_file(text, option=option)


def write_plots(results_path: Path, kinds: Sequence[str]) -> list[Path]:
    """Draw ``kinds`` for every column of a results file, beside it as ``<stem>_<kind>.png``."""
    from ..io.results_file import read_results
    from ..plots import plot

    from .outputs import IMAGE, check_outputs

    results = read_results(results_path)
    columns = list(range(results.column_count))
    outputs = {kind: results_path.with_name(f"{results_path.stem}_{kind}.png") for kind in kinds}
    check_outputs({f"figure {kind}": (path, IMAGE) for kind, path in outputs.items()}, inputs=[results_path])
    return [plot(results, kind, columns=columns, output=path) for kind, path in outputs.items()]
