"""``poregrain`` command line: it builds exactly the objects a Python user would.

Subcommands: ``run``, ``presets``, ``bench``, ``plot``, ``animate``, ``export``, ``table1``,
``assess`` (and more as they are registered below). Bad input is reported on one line with
exit status 2, before any work starts.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import traceback
from collections.abc import Sequence
from pathlib import Path

from . import __version__
from .errors import ConfigError, InstabilityError, PoregrainError, StorageError

#: Exit statuses of every subcommand (docs/user_guide.md, "Exit codes").
EXIT_OK = 0  # done (also: a resumed run that was already complete)
EXIT_INTERNAL = 1  # an internal error (a bug: the traceback is printed)
EXIT_BAD_INPUT = 2  # bad input: configuration, arguments, files, run folder (or held), memory
EXIT_UNSTABLE = 3  # the run went numerically unstable (the diagnosis is printed)
EXIT_STORAGE = 4  # a file could not be written (disk full, read-only, deleted): --resume later
EXIT_SIGINT = 130  # interrupted by SIGINT (Ctrl-C), 128 + 2
EXIT_SIGTERM = 143  # terminated by SIGTERM, 128 + 15


def _cmd_run(args: argparse.Namespace) -> int:
    from .config import load_config
    from .runner import prepare_run_folder, run_case

    if args.resume:
        out = args.resume
        if args.out and Path(args.out).resolve() != Path(args.resume).resolve():
            raise ConfigError(
                f"--resume {args.resume} names the run folder; drop --out {args.out}", "out"
            )
        prepare_run_folder(out, resume=True)
        if args.config or args.preset:
            config = load_config(args.config, preset=args.preset, overrides=args.set or [])
        elif args.set:
            config = load_config(Path(out) / "config.toml", overrides=args.set)
        else:
            config = None  # the folder's config.toml
    else:
        config = load_config(args.config, preset=args.preset, overrides=args.set or [])
        out = args.out or f"runs/{args.preset or 'default'}"
    summary = run_case(  # holds the folder: a second run into it is refused, naming this one
        config,
        out,
        resume=bool(args.resume),
        progress=False if args.no_progress else None,
        figures=not args.no_figures,
        overwrite=bool(args.overwrite) and not args.resume,
    )
    print(f"run folder: {out}")
    if summary.get("already_complete"):
        print(
            f"already complete: {summary.get('stop_reason')} at "
            f"t = {summary.get('simulated_time', float('nan')):.4g} s; nothing was run"
        )
        return 0
    head = summary.get("headline", summary.get("steady", {}))
    print(
        f"stopped: {summary['stop_reason']} at t = {summary['simulated_time']:.4g} s after "
        f"{summary['steps']} steps ({summary['wall_time_s']:.1f} s, "
        f"{summary['grain_steps_per_s']:.3g} grain-steps/s)"
    )
    if summary.get("stop_detail"):
        print(f"  {summary['stop_detail']}")
    if head:
        print("steady part:", json.dumps(head, default=str)[:400])
    return 0


def _cmd_presets(args: argparse.Namespace) -> int:
    from .config import describe_preset, list_presets

    presets = list_presets()
    if args.name:
        print(describe_preset(args.name))
        return 0
    width = max(map(len, presets))
    for name, text in presets.items():
        print(f"{name:<{width}}  {text}")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from .bench import format_bench, run_bench
    from .runner import use_wait_policy

    use_wait_policy(True)  # the bench times the parallel kernels too
    baseline = None
    if args.compare:
        from .bench import compare

        try:
            baseline = json.loads(Path(args.compare).read_text())
        except (OSError, ValueError) as exc:
            print(f"poregrain bench: --compare {args.compare}: {exc}", file=sys.stderr)
            return 2
        if args.rows != baseline.get("rows", 70):
            print(f"poregrain bench: --compare: the baseline is of {baseline.get('rows', 70)} "
                  f"rows, not --rows {args.rows}", file=sys.stderr)  # fmt: skip
            return 2
    result = run_bench(steps=args.steps, coupled=not args.dry_only, rows=args.rows)
    print(json.dumps(result, indent=2) if args.json else format_bench(result))
    if baseline is None:
        return 0
    try:
        report, ok = compare(result, baseline)
    except (KeyError, ValueError) as exc:
        print(f"poregrain bench: --compare {args.compare}: {exc}", file=sys.stderr)
        return 2
    print(report, file=sys.stderr if args.json else sys.stdout)
    return 0 if ok else 1


def _cmd_plot(args: argparse.Namespace) -> int:
    from .plot.run import plot_run

    for path in plot_run(args.dir, animation=False):
        print(path)
    return 0


def _cmd_animate(args: argparse.Namespace) -> int:
    from .plot.animation import animate

    for path in animate(args.dir, out=args.out, fps=args.fps):
        print(path)
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from .write.lammps import export_lammps
    from .write.vtk import export_vtk

    if not (args.vtk or args.lammps):
        raise PoregrainError("choose a format: --vtk and/or --lammps")
    for chosen, export, folder in (
        (args.vtk, export_vtk, "vtk"),
        (args.lammps, export_lammps, "lammps"),
    ):
        if not chosen:
            continue
        out = args.out
        if out is not None and args.vtk and args.lammps:
            out = f"{out}/{folder}"
        try:
            paths = export(args.dir, out_dir=out)
        except ValueError as error:  # e.g. no snapshots
            raise PoregrainError(str(error)) from error
        print(f"{len(paths)} files written to {paths[0].parent if paths else out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="poregrain", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"poregrain {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="run a simulation (default: the demo preset)")
    p.add_argument("config", nargs="?", help="TOML configuration file")
    p.add_argument("--preset", help="start from a preset (see `poregrain presets`)")
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a value, e.g. --set walls.normal_stress=5e6 (repeatable)",
    )
    p.add_argument("--out", help="run folder (default runs/<preset>)")
    p.add_argument(
        "--resume",
        metavar="DIR",
        help="continue the run in DIR from its checkpoint (--set may change run.duration, "
        "run.wall_time_limit, ...; a finished run is left alone)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="clear a non-empty --out folder holding a previous run first",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-figures", action="store_true", help="skip the figures at the end")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("presets", help="list the presets (Table 1 runs and the demo)")
    p.add_argument("name", nargs="?", help="show one preset in full")
    p.set_defaults(func=_cmd_presets)

    p = sub.add_parser("bench", help="grain-steps per second on the reference layer")
    p.add_argument("--json", action="store_true")
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--rows", type=int, default=70, help="layer rows (24 columns)")
    p.add_argument("--dry-only", action="store_true", help="skip the coupled case")
    p.add_argument(
        "--compare",
        metavar="BASELINE.json",
        help="print each phase's change against a baseline (a --json output), in units of a "
        "reference kernel timed in the same call; exit 1 when a phase is > 15 %% slower",
    )
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("plot", help="draw the figures of a run folder")
    p.add_argument("dir")
    p.set_defaults(func=_cmd_plot)

    p = sub.add_parser("animate", help="a GIF (and MP4 with ffmpeg) of a run's snapshots")
    p.add_argument("dir")
    p.add_argument("--out")
    p.add_argument("--fps", type=int, default=10)
    p.set_defaults(func=_cmd_animate)

    p = sub.add_parser("export", help="export a run for other tools")
    p.add_argument("dir")
    p.add_argument("--vtk", action="store_true", help="VTK files for ParaView")
    p.add_argument("--lammps", action="store_true", help="LAMMPS text dump of the grains for OVITO")
    p.add_argument(
        "--out", help="output folder (default DIR/vtk, DIR/lammps; both: OUT/vtk, OUT/lammps)"
    )
    p.set_defaults(func=_cmd_export)

    for register in _registrations():
        register(sub)
    return parser


def _registrations():
    """Subcommands contributed by other modules (each a ``register(subparsers)``)."""
    from .paper import commands as paper_commands

    out = [paper_commands.register]
    for module in (
        "poregrain.validation.commands",
        "poregrain.analysis.run_commands",
        "poregrain.paper.cli",
        "poregrain.ensemble.sweep",
    ):
        try:
            mod = __import__(module, fromlist=["register"])
        except ImportError:
            continue
        out.append(mod.register)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (see the ``EXIT_*`` constants)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "run" and not args.config and not args.preset and not args.resume:
        args.preset = "demo"
    if args.command == "run" and args.resume and args.overwrite:
        parser.error("--resume and --overwrite exclude each other")
    name = f"poregrain {args.command}"
    previous = _exit_on_sigterm()
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:
        # the reader of stdout went away (``poregrain sweep … --dry-run | head``): not an
        # error of the command; stdout is pointed at /dev/null so the exit flush is quiet
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except InstabilityError as err:
        notes = "".join(f"\n  {note}" for note in getattr(err, "__notes__", ()))
        print(f"{name}: numerically unstable: {err}{notes}", file=sys.stderr)
        return EXIT_UNSTABLE
    except StorageError as err:
        print(f"{name}: storage error: {err}", file=sys.stderr)
        return EXIT_STORAGE
    except (PoregrainError, ValueError) as err:  # parameter classes raise ValueError
        print(f"{name}: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (
        FileNotFoundError,
        NotADirectoryError,
        IsADirectoryError,
        FileExistsError,
        PermissionError,
    ) as err:  # a path the user gave
        print(f"{name}: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError as err:
        print(f"{name}: error: out of memory ({err or 'allocation failed'})", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"{name}: interrupted (SIGINT){_resume_hint(args)}", file=sys.stderr)
        return EXIT_SIGINT
    except SystemExit as stop:
        if stop.code == EXIT_SIGTERM:
            print(f"{name}: terminated (SIGTERM){_resume_hint(args)}", file=sys.stderr)
        raise
    except Exception as err:
        traceback.print_exc()
        print(
            f"{name}: internal error ({type(err).__name__}: {err}); this is a bug, please "
            "report it with the traceback above",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _resume_hint(args: argparse.Namespace) -> str:
    if args.command != "run":
        return ""
    return "; a started run writes a checkpoint first (continue with --resume DIR)"


def _exit_on_sigterm():
    """SIGTERM outside a running simulation (which handles it itself: checkpoint, then
    exit 143) also ends the command with status 143, running ``finally`` blocks on the way
    (cache locks, temporary files). Returns the previous handler, or None off the main
    thread."""
    if threading.current_thread() is not threading.main_thread():
        return None

    def stop(signum: int, frame: object) -> None:
        raise SystemExit(EXIT_SIGTERM)

    previous = signal.signal(signal.SIGTERM, stop)
    return signal.SIG_DFL if previous is None else previous


if __name__ == "__main__":
    sys.exit(main())
