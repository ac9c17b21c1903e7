"""The ``linesim`` command.

Subcommands are added as the layers they drive land; ``linesim --help`` lists what
this installation has.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from importlib import import_module
from pathlib import Path
from typing import TYPE_CHECKING, Any

from linesim import __version__

if TYPE_CHECKING:
    from linesim.config.ranges import Range

#: The most worker processes of a local Dask cluster: four per core (each simulates one run
#: and holds its tables; more only compete for the cores and the memory).
MAX_WORKERS_PER_CORE = 4


def _number_flag(kind: type, allowed: Range, unit: str = "") -> Callable[[str], float | int]:
    """An argparse ``type``: a finite number (an integer if ``kind`` is int) in ``allowed``;
    the error names the allowed range (argparse prefixes the flag)."""
    rng = allowed.text(unit)
    what = "an integer" if kind is int else "a finite number"

    def parse(text: str) -> float | int:
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what} in {rng}, got {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"expected {what} in {rng}, got {text!r}")
        if v not in allowed:
            raise argparse.ArgumentTypeError(f"{text} is outside the allowed range {rng}")
        return v

    return parse


def _lazy_flag(kind: type, bounds: Callable[[], tuple[Range, str]]
               ) -> Callable[[str], float | int]:
    """:func:`_number_flag` with its range and unit from ``bounds()``, called when the flag
    is first given: building the parser imports no config model (``linesim report`` and
    ``--help`` need none), a flag's check reads its range from them."""
    check: Callable[[str], float | int] | None = None

    def parse(text: str) -> float | int:
        nonlocal check
        if check is None:
            check = _number_flag(kind, *bounds())
        return check(text)

    return parse


def _field_flag(model: str, field: str, kind: type = float) -> Callable[[str], float | int]:
    """An argparse ``type`` checking a flag against the config field it sets (the range and
    unit are the field's, so flag and layout file accept the same values); ``model``: the
    model by its module and name in :mod:`linesim.config` (``"plant.HorizonConfig"``)."""
    def bounds() -> tuple[Range, str]:
        from linesim.config.ranges import field_range

        module, _, name = model.rpartition(".")
        return field_range(getattr(import_module(f"linesim.config.{module}"), name), (field,))

    return _lazy_flag(kind, bounds)


def _count_flag(high: int | None = None) -> Callable[[str], float | int]:
    """An argparse ``type``: a whole number >= 1 (and <= ``high``)."""
    def bounds() -> tuple[Range, str]:
        from linesim.config.ranges import Range

        return Range(1, True, high), ""

    return _lazy_flag(int, bounds)


class _Choices:
    """An argparse ``choices`` read from a constant of :mod:`linesim.config` when first
    used (checking a value, printing the help), not when the parser is built."""

    def __init__(self, module: str, name: str) -> None:
        self._where = (module, name)
        self._values: tuple[Any, ...] | None = None

    def _get(self) -> tuple[Any, ...]:
        if self._values is None:
            module, name = self._where
            self._values = tuple(getattr(import_module(f"linesim.config.{module}"), name))
        return self._values

    def __contains__(self, value: object) -> bool:
        return value in self._get()

    def __iter__(self) -> Iterator[Any]:
        return iter(self._get())

    def __len__(self) -> int:
        return len(self._get())


def _error(cmd: str, exc: Exception, sets: Sequence[str]) -> str:
    """The message of a refused input; an override that came from ``--set`` names the flag
    as it was given (``--set buffer.capacity=true: ...``)."""
    from linesim.config import OverrideError

    if isinstance(exc, OverrideError):
        for text in sets:
            if exc.path in (text, text.partition("=")[0].strip()):
                return f"linesim {cmd}: --set {text}: {exc}"
    return f"linesim {cmd}: {exc}"


def _cmd_run(args: argparse.Namespace) -> int:
    from linesim.api import run
    from linesim.config import ConfigError, parse_assignments

    try:
        res = run(args.config, hours=args.hours, panels=args.panels, seed=args.seed,
                  fidelity=args.fidelity, warmup=args.warmup, out=args.out, progress=not args.quiet,
                  cache=False if args.no_cache else True, replications=args.replications,
                  set=parse_assignments(args.set))
    except (ConfigError, FileNotFoundError, ValueError) as exc:
        print(_error("run", exc, args.set), file=sys.stderr)
        return 2
    k = res.kpis
    th = k["throughput"]
    if "intervals" in k:
        print(_replications_summary(k, res.interrupted))
    else:
        print(f"{'interrupted: ' if res.interrupted else ''}"
              f"{k['simulated_seconds'] / 3600:.2f} h simulated in {k['wall_seconds']:.1f} s: "
              f"{th['panels_per_hour']:.1f} panels/h, {th['patches_per_hour']:.0f} patches/h "
              f"after warm-up; {_bottleneck_line(k['bottleneck'])}")
    for name, path in res.files.items():
        print(f"  {name}: {path}")
    return 130 if res.interrupted else 0


def _bottleneck_line(b: dict) -> str:
    """The bottleneck as the CLI states it: the station and its shares of time as the sole
    and the shifting bottleneck (active-period method)."""
    if not b.get("component"):
        return "no bottleneck (no station was ever active)"
    return (f"bottleneck {b['component']} (sole {100 * b['sole']:.0f} %, shifting "
            f"{100 * b['shifting']:.0f} % of the time; active periods)")


def _pm(iv: dict, scale: float = 1.0, unit: str = "", nd: int = 1) -> str:
    """``mean ± half-width unit`` of a KPI interval (the half-width of the 95 % interval)."""
    if iv["low"] is None or iv["high"] is None:
        return f"{iv['mean'] * scale:.{nd}f}{unit} (n={iv['n']}, no interval)"
    half = (iv["high"] - iv["low"]) / 2 * scale
    return f"{iv['mean'] * scale:.{nd}f} ± {half:.{nd}f}{unit}"


def _replications_summary(k: dict, interrupted: bool) -> str:
    """The run summary of a run with replications: every figure with its 95 % interval."""
    iv = k["intervals"]
    n = k["replications"]
    b = k["bottleneck"]
    lines = [f"{'interrupted: ' if interrupted else ''}{n} replications of "
             f"{k['simulated_seconds'] / 3600:.2f} h in {k['wall_seconds']:.1f} s; after "
             f"warm-up, mean ± half-width of the 95 % t interval:",
             f"  throughput  {_pm(iv['throughput.panels_per_hour'], unit=' panels/h')}, "
             f"{_pm(iv['throughput.patches_per_hour'], unit=' patches/h', nd=0)}, "
             f"{_pm(iv['throughput.m2_per_hour'], unit=' m²/h')}"]
    if "lead_time.mean" in iv:
        lines.append(f"  lead time   {_pm(iv['lead_time.mean'], 1 / 60, ' min')} mean, "
                     f"{_pm(iv['lead_time.p95'], 1 / 60, ' min')} p95")
    lines.append(f"  WIP         {_pm(iv['wip.mean'], unit=' panels')}")
    if b.get("component"):
        main = b["component"]
        share = b["replications"].get(main, 0.0)
        others = ", ".join(f"{c} {100 * v:.0f} %" for c, v in b["replications"].items()
                           if c != main)
        lines.append(
            f"  bottleneck  {main}: the main bottleneck in {100 * share:.0f} % of the "
            f"replications{f' (also {others})' if others else ''}; sole "
            f"{_pm(iv['bottleneck.sole'], 100, ' %', 0)}, shifting "
            f"{_pm(iv['bottleneck.shifting'], 100, ' %', 0)} of the time (active periods)")
    return "\n".join(lines)


def _cmd_show(args: argparse.Namespace) -> int:
    from linesim.api import show
    from linesim.config import ConfigError, parse_assignments

    try:
        text = show(args.config, set=parse_assignments(args.set))
    except (ConfigError, FileNotFoundError, ValueError) as exc:
        print(_error("show", exc, args.set), file=sys.stderr)
        return 2
    sys.stdout.write(text)
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    from linesim.config.reference import (
        layout_reference,
        layout_schema,
        schema_text,
        study_schema,
    )

    if args.markdown:
        sys.stdout.write(layout_reference())
    else:
        sys.stdout.write(schema_text(study_schema() if args.study else layout_schema()))
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from linesim.config import ConfigError, parse_assignments
    from linesim.study import load_study, run_study

    try:
        study = load_study(args.study, set=parse_assignments(args.set))
        res = run_study(study, args.out, executor="serial" if args.serial else "dask",
                        scheduler=args.scheduler, workers=args.workers,
                        progress=not args.quiet, keep_runs=True if args.keep_runs else None)
    except (ConfigError, FileNotFoundError, ValueError) as exc:
        print(f"linesim sweep: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("linesim sweep: interrupted; the finished runs are in the store, the same "
              "command resumes", file=sys.stderr)
        return 130
    cfg = study.config
    sm = res.summary
    print(f"{study.name}: {len(study.scenarios)} scenarios x {cfg.replications} replications;"
          f" {res.executed} runs simulated now, {res.failed} failed; {res.wall_seconds:.1f} s")
    from linesim.study.stats import rank

    order = rank(sm, study.rank_by, cfg.rank_order)
    rows = [["scenario", *cfg.kpis]]
    for name in order:
        cells = [name]
        for k in cfg.kpis:
            r = sm[(sm["scenario"] == name) & (sm["kpi"] == k)].iloc[0]
            cells.append(f"{r['mean']:.4g} ± {r['half_width']:.2g}")
        rows.append(cells)
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for r in rows:
        print("  ".join(c.ljust(w) if i == 0 else c.rjust(w)
                        for i, (c, w) in enumerate(zip(r, widths, strict=True))))
    for name, path in res.files.items():
        print(f"  {name}: {path}")
    return 1 if res.failed else 0


def _cmd_report(args: argparse.Namespace) -> int:
    from linesim.record.store import StoreError
    from linesim.report import report_from_store

    try:
        path = report_from_store(args.dir)
    except (StoreError, FileNotFoundError) as exc:
        print(f"linesim report: {exc}", file=sys.stderr)
        return 2
    print(path)
    return 0


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from linesim.config import ConfigError
    from linesim.study import calibrate as cal

    def note(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    try:
        fits = [cal.parse_parameter(f) for f in args.fit]
        res = cal.calibrate(args.config, args.targets, fits, seeds=args.seeds,
                            max_evaluations=args.max_evaluations,
                            progress=None if args.quiet else note)
        print(cal.format_report(res))
        if args.out:
            command = " ".join(["linesim calibrate", args.config, args.targets,
                                *(f"--fit {f}" for f in args.fit),
                                *(["--seeds", *map(str, args.seeds)] if args.seeds else []),
                                f"--out {args.out}"])
            print(f"wrote {cal.write_calibrated_layout(res, args.out, command=command)}")
    except (cal.CalibrationError, ConfigError, FileNotFoundError, ValueError) as exc:
        print(f"linesim calibrate: {exc}", file=sys.stderr)
        return 2
    return 0


def _cmd_figures(args: argparse.Namespace) -> int:
    from linesim.figures import available, generate

    if args.list:
        for name, fig in available().items():
            print(f"{name:12s} {fig.title}")
        return 0
    names = args.names or None
    try:
        written = generate(Path(args.out), names=names, progress=not args.quiet)
    except KeyError as exc:
        print(f"linesim figures: {exc.args[0]}", file=sys.stderr)
        return 2
    for path in written:
        print(path)
    return 0


def _add_set(p: argparse.ArgumentParser, what: str = "the layout") -> None:
    p.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help=f"change a parameter of {what} by its dotted YAML path, e.g. "
                        "control.camera.delay=0.2 or lines.0.robot.t_patch=1.5 (the value "
                        "is YAML: a number, a word, [a, list] or {a: section}); repeatable")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="linesim",
        description="Discrete-event simulator of wood-patching lines for shuttering panels.",
        epilog="Shipped layouts: envisaged (default), prototype, fig5_3. "
               "See README.md for the layout YAML and the results store.",
    )
    parser.add_argument("--version", action="version", version=f"linesim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p_run = sub.add_parser("run", help="simulate a plant layout (YAML) and write its results")
    p_run.add_argument("config", nargs="?", default=None,
                       help="layout file or shipped layout name (default: envisaged)")
    g = p_run.add_mutually_exclusive_group()
    g.add_argument("--hours", type=_field_flag("plant.HorizonConfig", "hours"),
                   help="simulated hours (default: the layout's)")
    g.add_argument("--panels", type=_field_flag("plant.HorizonConfig", "panels", int),
                   help="stop after this many panels have left")
    p_run.add_argument("--seed", type=_field_flag("plant.PlantLayout", "seed", int),
                       help="random seed (default: the layout's)")
    p_run.add_argument("--fidelity", choices=_Choices("control", "FIDELITIES"),
                       metavar="FIDELITY",  # (argparse would list the choices when built)
                       help="positioning fidelity, one of %(choices)s (default: the layout's)")
    p_run.add_argument("--warmup", type=_field_flag("plant.HorizonConfig", "warmup"),
                       help="warm-up hours excluded from the KPIs")
    p_run.add_argument("--out", default="out", help="output folder (default: ./out)")
    p_run.add_argument("--replications", type=_field_flag("study.StudyConfig", "replications", int),
                       default=1, metavar="N",
                       help="independent replications (SeedSequence seeds, in parallel "
                            "processes): mean KPIs with 95 %% intervals (default: 1)")
    p_run.add_argument("--no-cache", action="store_true", help="do not use the program cache")
    p_run.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_set(p_run)
    p_run.set_defaults(func=_cmd_run)

    p_show = sub.add_parser("show", help="print the resolved layout (every default) as YAML")
    p_show.add_argument("config", nargs="?", default=None,
                        help="layout file or shipped layout name (default: envisaged)")
    _add_set(p_show)
    p_show.set_defaults(func=_cmd_show)

    p_schema = sub.add_parser("schema", help="print the JSON Schema of a layout (for editors "
                                            "with a YAML language server)")
    p_schema.add_argument("--study", action="store_true",
                          help="the schema of a study file instead")
    p_schema.add_argument("--markdown", action="store_true",
                          help="the layout reference page (docs/layout.md) instead")
    p_schema.set_defaults(func=_cmd_schema)

    p_sw = sub.add_parser("sweep", help="run a what-if study (YAML) on Dask")
    p_sw.add_argument("study", help="study file (e.g. experiments/lines_needed.yaml)")
    p_sw.add_argument("--out", default=None,
                      help="study folder (default: ./out/<study name>); rerun to resume")
    p_sw.add_argument("--scheduler", default=None,
                      help="address of an existing Dask scheduler (default: a local cluster)")
    p_sw.add_argument("--workers", default=None,
                      type=_count_flag(MAX_WORKERS_PER_CORE * (os.cpu_count() or 1)),
                      help="worker processes of the local cluster (default: cores)")
    p_sw.add_argument("--serial", action="store_true", help="run in this process, no Dask")
    p_sw.add_argument("--keep-runs", action="store_true",
                      help="keep each run's full output in runs/<scenario>/<replication>/")
    p_sw.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_set(p_sw, "every scenario's layout")
    p_sw.set_defaults(func=_cmd_sweep)

    p_rep = sub.add_parser("report", help="regenerate the report from a results store")
    p_rep.add_argument("dir", help="output folder of a run (holds results.sqlite)")
    p_rep.set_defaults(func=_cmd_report)

    p_fig = sub.add_parser("figures", help="regenerate the thesis figures as PNG")
    p_fig.add_argument("names", nargs="*", help="figure names (default: all); see --list")
    p_fig.add_argument("--out", default="figures", help="output folder (default: ./figures)")
    p_fig.add_argument("--list", action="store_true", help="list the figures and exit")
    p_fig.add_argument("--quiet", action="store_true", help="no progress output")
    p_fig.set_defaults(func=_cmd_figures)

    p_cal = sub.add_parser("calibrate", help="fit layout parameters to measured targets (CSV)")
    p_cal.add_argument("config", help="layout file to calibrate")
    p_cal.add_argument("targets", help="targets CSV: target,statistic,measured,tolerance[,...]")
    p_cal.add_argument("--fit", action="append", required=True, metavar="PATH=LO:HI[:START]",
                       help="a parameter to fit by its layout path, with bounds (repeatable)")
    p_cal.add_argument("--seeds", type=_field_flag("plant.PlantLayout", "seed", int), nargs="+",
                       help="common random numbers: the "
                       "seeds of every evaluation (default: the layout's seed)")
    p_cal.add_argument("--max-evaluations", type=_count_flag(),
                       default=60,
                       help="least-squares evaluations at most (default 60)")
    p_cal.add_argument("--out", help="write the calibrated layout (YAML) here")
    p_cal.add_argument("--quiet", action="store_true", help="no progress output")
    p_cal.set_defaults(func=_cmd_calibrate)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv``; returns the exit status (2 for bad input: argparse's
    convention, also for a flag out of range)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) or a bad flag (2), already printed
        return exc.code if isinstance(exc.code, int) else 2
    if args.command is None:
        parser.print_help()
        return 0
    return int(args.func(args))


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
