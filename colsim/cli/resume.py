"""``colsim resume OUT.h5``: continue an interrupted run from the checkpoint in its results file.

The file is checked first (:func:`colsim.io.checkpoint.load_checkpoint`): a file that is not a
colsim results file, is damaged, has no checkpoint, or whose run this process could not
reproduce (another scene, a missing or changed plugin, another colsim or Warp) is refused with
one message and exit code 2.  The run then continues on the device the file names (or
``--device``) and writes into the same file, on this machine or, with ``--cluster``, as shards on a
Dask cluster (a file a sharded run left keeps its shards: only what no shard computed is computed); on the same device and precision the finished file
is bit for bit the one an uninterrupted run writes.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..scene.devices import DEVICE_HELP
from ..io.checkpoint import load_checkpoint
from ..io.results_file import read_results
from ..ui import RunSummary
from .common import add_plugin_option, load_plugins, output_path
from ..io.shards import read_shard_checkpoints
from .outputs import JSON, check_outputs
from .run import EXIT_INTERRUPTED, add_cluster_options, add_run_options, checkpoint_seconds, cluster_runner, print_summary, simulate_with_views

__all__ = ["register", "resume"]


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "resume", help="continue an interrupted run from its last checkpoint",
        description="Continue a run that was stopped (Ctrl-C, SIGTERM) or killed from the checkpoint in its results file, writing into "
                    "the same file. On the same device and precision the result is bitwise that of an uninterrupted run.")
    parser.add_argument("results", metavar="OUT.h5", help="a results file written by colsim run")
    add_plugin_option(parser)
    add_run_options(parser, device_help=f"{DEVICE_HELP}; default: the device(s) the file was written on")
    add_cluster_options(parser)
    parser.set_defaults(func=resume)


def resume(args: argparse.Namespace) -> int:
    load_plugins(args.plugin)
    seconds = checkpoint_seconds(args.checkpoint_every)
    summary_json = output_path(args.summary_json, option="--summary-json") if args.summary_json is not None else None
    path = Path(args.results)
    if summary_json is not None:
        check_outputs({"--summary-json": (summary_json, JSON)}, inputs=args.plugin, in_place=path)
    checkpoint = load_checkpoint(path)
    if checkpoint.complete:
        print(path if args.quiet else f"colsim: {path} holds a complete run; nothing to resume", file=sys.stdout if args.quiet else sys.stderr)
        return 0
    if checkpoint.note:
        print(f"colsim resume: {path}: {checkpoint.note}", file=sys.stderr)
    scene = checkpoint.scene.with_value("run.device", args.device or str(checkpoint.attrs.get("device", checkpoint.scene.run.device)))
    duration = checkpoint.attrs.get("duration", scene.run.duration)
    header = f"colsim resume: {path}\n  from t = {checkpoint.time:g} s of {duration:g} s (its last checkpoint) on {scene.run.device}"
    shards = read_shard_checkpoints(path, checkpoint.sample_index)
    if shards is not None:
        ahead = sum(s.sample_index > checkpoint.sample_index for s in shards)
        done = sum(s.sample_index >= checkpoint.attrs.get("sample_count", -1) for s in shards)
        header += (f"\n  {len(shards)} shards: {done} complete, {ahead - done} further on, {len(shards) - ahead} at the checkpoint"
                   f" (only the samples no shard has computed are computed)")
    with cluster_runner(args, shard_checkpoints=shards, local=shards is not None) as runner:
        result = simulate_with_views(scene, output=path, attrs={"command": args.command_line}, header=None if args.quiet else header,
                                     checkpoint_seconds=seconds, state=checkpoint.state(), runner=runner)
    # this segment's result lacks the samples before the checkpoint: the file has the whole run
    print_summary(RunSummary.from_file(read_results(path)), quiet=args.quiet, summary_json=summary_json)
    return 0 if result.complete else EXIT_INTERRUPTED
