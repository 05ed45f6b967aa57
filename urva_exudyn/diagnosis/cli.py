"""``urva diagnose`` and ``urva blind-trial`` (the lead wires :func:`register` into ``urva_exudyn.cli``)."""
from __future__ import annotations

from ..errors import InputError

__all__ = ["register"]


def register(commands, common) -> None:
    """Add the ``diagnose`` and ``blind-trial`` sub-commands to argparse ``commands``.

    Parameters
    ----------
    commands : argparse._SubParsersAction
        The sub-parsers of the ``urva`` parser.
    common : argparse.ArgumentParser
        The parent parser of the options every command takes (``--quiet``).
    """
    p = commands.add_parser(
        "diagnose", parents=[common], help="where the model misses a measurement, and which effect explains it",
        description="Align every run of a measurement with the model, map the gap by sensor, one-third-octave "
                    "band and time window, fit every candidate effect on some runs and judge it on the others; "
                    "writes diagnosis.json, report.md and figures.")
    p.add_argument("measurement", help="measurement folder (runs of measurement.toml + signals.csv) or UFF file")
    p.add_argument("--scenario", help="base scenario TOML (default: the built-in haeren_t2000.toml)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value, dotted; repeatable")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--effects", nargs="+", metavar="EFFECT", help="only these effects of the catalogue")
    p.add_argument("--band", nargs=2, type=float, metavar=("F_LO", "F_HI"), default=None,
                   help="comparison band in Hz (default 4 500)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address, e.g. tcp://host:8786: the pass-bys of the fitted runs go to that "
                        "cluster (default: local worker processes)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: min(2, CPUs))")
    p.add_argument("--no-combine", action="store_true",
                   help="skip the forward selection (a second effect on top of the first)")
    p.add_argument("--no-resume", action="store_true",
                   help="start anew: ignore the steps an interrupted diagnosis into the same --out kept "
                        "(default: read them back and go on)")
    p.set_defaults(func=_run_diagnose)

    b = commands.add_parser(
        "blind-trial", parents=[common], help="virtual measurements with a hidden effect, diagnosed and scored",
        description="Generate virtual measurements (an effect drawn at random, or none; the four standard runs; "
                    "sensor noise; a random time origin), seal the truth, diagnose, unseal and score.")
    b.add_argument("--cases", type=int, default=3, help="number of random cases (default 3)")
    b.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    b.add_argument("--effects", nargs="+", metavar="EFFECT", help="one case per effect named, instead of random")
    b.add_argument("--scenario", help="base scenario TOML (default: the built-in one with short records)")
    b.add_argument("--out", required=True, help="output folder")
    b.add_argument("--mode", choices=("inverse", "model_form_error"), default="inverse",
                   help="inverse: campaigns from the diagnosis's own model; model_form_error: from a different "
                        "model (stiffness and soil speeds off by 2-5 %%, exact Lamb soil)")
    b.add_argument("--realistic", action="store_true",
                   help="whole-vehicle records, 1-2 %% noise, drift on the ground channels, 4096 Hz, 1 us time stamps")
    b.set_defaults(func=_run_blind)


def _run_diagnose(args) -> None:
    from ..scenario import load_scenario
    from .align import DEFAULT_BAND_HZ
    from .effects import EFFECTS
    from .report import diagnose
    for name in args.effects or ():
        if name not in EFFECTS:
            raise InputError(f"unknown effect (allowed: {', '.join(EFFECTS)})", source="--effects", value=name)
    if args.workers is not None and args.workers < 1:
        raise InputError("must be >= 1", source="--workers", value=args.workers)
    scenario = load_scenario(args.scenario, args.overrides)
    d = diagnose(args.measurement, scenario, out=args.out, effects=args.effects,
                 band_hz=tuple(args.band) if args.band else DEFAULT_BAND_HZ, plots=not args.no_plots,
                 progress=not args.quiet, scheduler=args.scheduler, workers=args.workers,
                 combine=not args.no_combine, resume=not args.no_resume)
    if not args.quiet:
        from .report import verdict_text
        print(verdict_text(d))


def _run_blind(args) -> None:
    from ..files import atomic_output_dir
    from ..scenario import load_scenario
    from .blind import DRAW, TRIAL_OVERRIDES, blind_trial
    if args.cases < 1 and not args.effects:
        raise InputError("must be >= 1", source="--cases", value=args.cases)
    for name in args.effects or ():
        if name not in DRAW:
            raise InputError(f"unknown effect (allowed: {', '.join(DRAW)})", source="--effects", value=name)
    scenario = load_scenario(args.scenario, None if args.scenario else TRIAL_OVERRIDES)
    with atomic_output_dir(args.out) as staging:
        result = blind_trial(scenario, staging, cases=args.cases, effects=args.effects, seed=args.seed,
                             progress=not args.quiet, mode=args.mode, realistic=args.realistic)
    if not args.quiet:
        print(result.table())
