"""Command-line interface: ``stickslip-ctrl``."""

from __future__ import annotations

import argparse
import sys

from .. import __version__

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    from ..synthesis.methods import design_methods

    methods = design_methods()  # the one registry: what is registered when the parser is built is offered
    method_help = "; ".join(f"{m.name}: {m.description}" for m in methods.values())
    parser = argparse.ArgumentParser(
        prog="stickslip-ctrl",
        description="Analysis and control of torsional stick-slip in rotary drilling "
        "(after Besselink et al., IEEE TCST 2016).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    rep = commands.add_parser(
        "reproduce",
        help="run the paper's analysis and write results to a folder",
        description="Run the paper's analysis on the default parameters and write "
        "summary.json (and what else is available) into --out.",
    )
    rep.add_argument("--out", required=True, help="output folder (created if missing)")
    rep.add_argument("--quick", action="store_true", help="a smaller, faster run")
    rep.add_argument(
        "--format", choices=["png", "pdf", "svg"], default="png", help="figure format (png at 150 dpi; default png)"
    )
    rep.add_argument(
        "--rig",
        default=None,
        metavar="FILE",
        help="a rig file (TOML, SI or scaled; see stickslip_ctrl.rig): its numbers instead of the "
        "paper's default parameters",
    )
    des = commands.add_parser(
        "design",
        help="design a controller for a rig file and check it on the full model",
        description="Design one controller for a rig (default: the package's default "
        "parameters) and write design.json and report.md (gains in scaled and "
        "SI units, spectrum, margins, a full-model check) into --out.",
    )
    des.add_argument("--rig", default=None, metavar="FILE", help="a rig file (TOML; default: besselink2016())")
    des.add_argument("--method", required=True, choices=list(methods), help=method_help)
    des.add_argument("--out", required=True, help="output folder (created if missing)")
    cmp = commands.add_parser(
        "compare",
        help="the paper's designs against industrial baselines, with torque limits",
        description="Run every industrial baseline (stiff speed loop, SoftSpeed PI, soft "
        "torque, Z-Torque, best PI) and the paper's designs on the Fig. 3 scenario "
        "with and without the torque range 0 <= R <= 2 R0; writes compare.csv, "
        "compare.md, compare.png and the robustness maps maps.csv, maps.png "
        "into --out.",
    )
    cmp.add_argument("--out", required=True, help="output folder (created if missing; its maps resume)")
    cmp.add_argument("--rig", default=None, metavar="FILE", help="a rig file (TOML; default: besselink2016())")
    cmp.add_argument("--quick", action="store_true", help="a 4 x 3 robustness grid instead of 7 x 5")
    cmp.add_argument("--no-maps", action="store_true", help="the default-scenario table and figure only")
    cmp.add_argument("--workers", type=int, default=None, help="worker processes of the maps (default: CPU count)")
    sw = commands.add_parser(
        "sweep",
        help="robustness of designs across parameters (resumable)",
        description="Evaluate designs over a parameter grid or seeded Monte Carlo samples on "
        "the full model; writes "
        "Parquet chunks, table.csv, robustness.csv and map.png into --out.",
    )
    sw.add_argument(
        "--design",
        action="append",
        choices=["open", *methods],
        default=None,
        help="a design to evaluate (repeatable): open: the rig's open loop; "
        + method_help
        + " (an uncertainty box from --robust-bounds)",
    )
    sw.add_argument(
        "--robust-bounds",
        action="append",
        default=None,
        metavar="FIELD=LOW:HIGH",
        help="an uncertain field of the robust design (repeatable; default: the benchmark box "
        "omega0=3:9 and v0 in [0.5, 1.5] x nominal)",
    )
    sw.add_argument(
        "--grid",
        action="append",
        default=None,
        metavar="FIELD=START:STOP:COUNT",
        help="a grid axis over a DrillingParameters field (repeatable; or --samples with --bounds)",
    )
    sw.add_argument(
        "--samples",
        type=int,
        default=None,
        metavar="N",
        help="Monte Carlo: N samples drawn uniformly (seeded) from the --bounds box",
    )
    sw.add_argument(
        "--bounds",
        action="append",
        default=None,
        metavar="FIELD=LOW:HIGH",
        help="an interval of a DrillingParameters field for --samples (repeatable)",
    )
    sw.add_argument("--seed", type=int, default=0, help="seed of the --samples draw (default 0)")
    sw.add_argument("--out", required=True, help="output folder (an existing one resumes its sweep)")
    sw.add_argument(
        "--rig",
        default=None,
        metavar="FILE",
        help="a rig file (TOML): the nominal point of the sweep and its designs (the grid and bounds "
        "stay in the scaled fields of DrillingParameters)",
    )
    sw.add_argument(
        "--gain",
        action="append",
        default=None,
        metavar="FILE",
        help="a saved design (design.json of 'stickslip-ctrl design') or a bare gain F (a JSON list "
        "of four numbers) to evaluate too (repeatable)",
    )
    sw.add_argument(
        "--t-end",
        type=float,
        default=60.0,
        help="simulated time per sample (default 60; the verdict window needs at least three torsional "
        "periods after each design's transient, and the sweep says the minimum)",
    )
    sw.add_argument(
        "--max-steps",
        type=int,
        default=None,
        metavar="N",
        help="the most RK4 steps of one run (default 10,000,000); a run that needs more is reported 'not simulated'",
    )
    sw.add_argument("--backend", choices=["embedded", "dask"], default="embedded")
    sw.add_argument("--address", default=None, help="Dask scheduler address (default: a LocalCluster)")
    sw.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``stickslip-ctrl`` with ``argv``.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code: 0 done, 1 a job failed (one line on stderr), 2 a usage error, 130 interrupted.
    """
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    if args.command == "reproduce":
        from .reproduce import reproduce

        if not args.out.strip():
            parser.error("argument --out: must name a folder, got an empty path")
        return _run_job(
            "reproduce", lambda: reproduce(args.out, quick=args.quick, log=_log, format=args.format, rig=_rig(args.rig))
        )
    if args.command == "design":
        if not args.out.strip():
            parser.error("argument --out: must name a folder, got an empty path")
        from .rig_design import design_rig

        return _run_job("design", lambda: design_rig(_rig(args.rig), args.method, args.out, log=_log))
    if args.command == "compare":
        if not args.out.strip():
            parser.error("argument --out: must name a folder, got an empty path")
        if args.workers is not None and args.workers < 1:
            parser.error(f"argument --workers: must be a whole number >= 1, got {args.workers}")
        from .compare import write_comparison

        return _run_job(
            "compare",
            lambda: write_comparison(
                args.out, rig=_rig(args.rig), quick=args.quick, maps=not args.no_maps, workers=args.workers, log=_log
            ),
            interrupted="interrupted; rerun the same command to resume the maps",
        )
    if args.command == "sweep":
        if not args.design and not args.gain:
            parser.error("give at least one --design or --gain to evaluate")
        if not args.out.strip():
            parser.error("argument --out: must name a folder, got an empty path")
        if args.workers is not None and args.workers < 1:
            parser.error(f"argument --workers: must be a whole number >= 1, got {args.workers}")
        if (args.grid is None) == (args.samples is None):
            parser.error(
                "give the samples either as --grid axes or as --samples N with --bounds, not "
                + ("both" if args.grid else "neither")
            )
        if args.max_steps is not None and args.max_steps < 1:
            parser.error(f"argument --max-steps: must be a whole number >= 1, got {args.max_steps}")
        if args.samples is not None and args.samples < 1:
            parser.error(f"argument --samples: must be a whole number >= 1, got {args.samples}")
        if args.samples is not None and not args.bounds:
            parser.error("argument --samples: needs at least one --bounds FIELD=LOW:HIGH")
        if args.bounds and args.samples is None:
            parser.error("argument --bounds: applies to --samples only (a grid is given by --grid)")
        return _run_job("sweep", lambda: _sweep(args), interrupted="interrupted; rerun the same command to resume")
    parser.error(f"unknown command {args.command!r}")
    return 2


def _log(message: str) -> None:
    print(message, flush=True)


def _run_job(command: str, job, *, interrupted: str | None = None) -> int:
    """Run ``job()``: 0 when it finishes; a failure is one line on stderr naming the error and exit
    code 1; Ctrl-C of a resumable job (``interrupted``, its hint) exit code 130."""
    try:
        job()
    except KeyboardInterrupt:
        if interrupted is None:
            raise
        print(interrupted, file=sys.stderr)
        return 130
    except Exception as exc:  # report the failing step and exit non-zero
        print(f"stickslip-ctrl {command} failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    return 0


def _rig(path):
    """The rig of ``--rig`` (``None`` without one: the default parameters)."""
    if path is None:
        return None
    from ..rig import load_rig

    return load_rig(path)


def _saved_gain(path: str):
    """A design from ``design.json``, or a bare gain from a JSON list (``--gain``)."""
    import json
    from pathlib import Path

    import numpy as np

    from ..errors import ArgumentError
    from ..synthesis._serial import load_design

    file = Path(path)
    if not file.is_file():
        raise FileNotFoundError(f"--gain: no file at {path!r}")
    try:
        data = json.loads(file.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ArgumentError(f"--gain {path}: not JSON ({exc})") from exc
    if isinstance(data, dict):
        try:
            return load_design(data)
        except ArgumentError as exc:
            raise ArgumentError(f"--gain {path}: {exc}") from exc
    gain = np.asarray(data, dtype=float)
    if gain.size != 4:
        raise ArgumentError(f"--gain {path}: a bare gain F holds four numbers, got shape {gain.shape}")
    return gain.reshape(1, 4)


def _fields(option: str, texts, parse) -> dict:
    """``FIELD=...`` arguments of a repeatable option as a dict, a field given twice refused."""
    from ..errors import ArgumentError

    parsed = {}
    for text in texts:
        name, value = parse(text)
        if name in parsed:
            raise ArgumentError(f"{option} names the field {name!r} twice; give each field once")
        parsed[name] = value
    return parsed


def _sweep_point(rig, rig_path, saved: dict):
    """The sweep's nominal parameters and design target: the rig's, else the saved designs' own (all
    alike), else the default; a saved design made for other parameters than ``--rig`` is refused."""
    from ..errors import ArgumentError
    from ..params import besselink2016

    held = {path: design for path, design in saved.items() if getattr(design, "parameters", None) is not None}
    if rig is not None:
        for path, design in held.items():
            if design.parameters != rig.params:
                raise ArgumentError(
                    f"--gain {path} was designed for other parameters than --rig {rig_path} "
                    f"({_differences(design.parameters, rig.params)}); design it for this rig, or drop --rig "
                    "to sweep around the design's own parameters"
                )
        return rig.params, rig.design_target
    if not held:
        return besselink2016(), besselink2016()
    first_path, first = next(iter(held.items()))
    for path, design in held.items():
        if design.parameters != first.parameters:
            raise ArgumentError(
                f"--gain {path} and --gain {first_path} were designed for different parameters "
                f"({_differences(design.parameters, first.parameters)}); sweep them one at a time or give --rig"
            )
    target = first.physical if first.physical is not None else first.parameters
    return first.parameters, target


def _differences(a, b) -> str:
    fields = a.as_dict()
    other = b.as_dict()
    return ", ".join(f"{k} {fields[k]:.6g} against {other[k]:.6g}" for k in fields if fields[k] != other[k])


def _sweep(args) -> None:
    from pathlib import Path

    from ..robustness import benchmark_box, parse_bounds, parse_grid, plan_sweep, sweep
    from ..synthesis.methods import design, design_method
    from ..synthesis.robust import as_uncertainty

    grid = _fields("--grid", args.grid, parse_grid) if args.grid else None
    bounds = _fields("--bounds", args.bounds, parse_bounds) if args.bounds else None
    samples = {"grid": grid} if grid else {"samples": args.samples, "bounds": bounds, "seed": args.seed}
    rig = _rig(args.rig)
    names = list(dict.fromkeys(args.design or []))
    files = {
        f"gain:{Path(path).stem}" if len(args.gain) == 1 else f"gain{i}:{Path(path).stem}": path
        for i, path in enumerate(args.gain or [])
    }
    saved = {name: _saved_gain(path) for name, path in files.items()}
    params, target = _sweep_point(rig, args.rig, {files[name]: design for name, design in saved.items()})
    box = _fields("--robust-bounds", args.robust_bounds, parse_bounds) if args.robust_bounds else benchmark_box(params)
    if any(name != "open" and design_method(name).takes_uncertainty for name in names):
        as_uncertainty(params, box)  # checked before any design work
    # the grid, the horizon and the folder are checked before any design work
    plan_sweep(params=params, **samples, t_end=args.t_end, out=args.out, open_loop="open" in names)
    designs = {}
    for name in names:
        print(f"designing {name} ...", flush=True)
        if name == "open":
            designs[name] = None
        else:
            designs[name] = design(target, name, uncertainty=box if design_method(name).takes_uncertainty else None)
    designs.update(saved)
    result = sweep(
        designs,
        params=params,
        **samples,
        t_end=args.t_end,
        out=args.out,
        backend=args.backend,
        address=args.address,
        workers=args.workers,
        max_steps=args.max_steps,
    )
    out = Path(args.out)
    result.table.to_csv(out / "table.csv", index=False)
    summary = result.robustness()
    summary.to_csv(out / "robustness.csv")
    print(summary.to_string())
    refused = result.table[result.table["status"] == "not simulated"]
    if len(refused):
        print(f"{len(refused)} of {len(result.table)} rows not simulated, for example: {refused['message'].iloc[0]}")
    if len(result.fields) >= 2:
        result.map_figure(result.fields[0], result.fields[1]).savefig(out / "map.png", dpi=100, bbox_inches="tight")
    print(f"wrote {out / 'table.csv'}, {out / 'robustness.csv'}" + (", map.png" if len(result.fields) >= 2 else ""))


if __name__ == "__main__":
    raise SystemExit(main())
