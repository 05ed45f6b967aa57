"""The ``urva`` command.

Each sub-command is a small function that parses nothing itself: argparse
does, and the function calls the public API and writes the files of the
command-line contract (README) through :func:`~urva_exudyn.files.atomic_output_dir`.
User errors (:class:`~urva_exudyn.errors.UrvaError`) become one line on
stderr and exit code 2, solver failures
(:class:`~urva_exudyn.errors.SolverError`) exit code 3, and Ctrl-C exit
code 130.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import SolverError, UrvaError

__all__ = ["main"]


def _build_parser() -> argparse.ArgumentParser:
    """The parser of every sub-command (those of the soil, sweep and diagnosis packages included)."""
    parser = argparse.ArgumentParser(
        prog="urva",
        description="Tram vibrations from wheel/rail contact to the ground (Exudyn + Green's functions).")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--quiet", action="store_true", help="no progress bars or text summary")
    _add_run(commands, common)
    _add_receptance(commands, common)
    _add_identify_track(commands, common)
    _add_models(commands, common)
    from .diagnosis.cli import register as register_diagnose
    from .soil.cli import register as register_soil
    from .sweeps.cli import register as register_sweep
    from .track_cli import register as register_track
    register_track(commands, common)
    register_soil(commands, common)
    register_sweep(commands, common)
    register_diagnose(commands, common)
    return parser


# -- urva run ----------------------------------------------------------------

def _add_run(commands, common) -> None:
    p = commands.add_parser(
        "run", parents=[common], help="pass-by, sleeper forces, ground vibration and indicators",
        description="Simulate a pass-by (Exudyn) and the ground response (Green's functions); writes "
                    "summary.json, signals.csv, figures and the Exudyn solution file. Without a scenario "
                    "the built-in default (Haeren track and soil, T2000 bogie, 1 mm x 5 mm step).")
    p.add_argument("scenario", nargs="?", help="scenario TOML (default: the built-in haeren_t2000.toml)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value, dotted (e.g. conditions.speed_m_s=8.3); repeatable")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--no-solution-file", action="store_true", help="skip the Exudyn solution file")
    p.add_argument("--wave-field", action="store_true",
                   help="also animate the ground wave field around the step (wave_field.gif, .png; ~10 s more)")
    p.add_argument("--vtk", action="store_true",
                   help="also write vtk/: the rail deflection and the ground-surface motion over time for ParaView "
                        "(rail_deflection.pvd, ground_surface.pvd; the surface takes ~15 s more)")
    p.set_defaults(func=_run_run)


def _run_run(args) -> None:
    from .files import atomic_output_dir
    from .job import run, text_summary, wave_field_map, write_run, write_vtk, write_wave_field
    from .scenario import load_scenario

    scenario = load_scenario(args.scenario, args.overrides)
    with atomic_output_dir(args.out) as out:
        solution = None if args.no_solution_file else out / "passby.sol"
        result = run(scenario, solution_file=solution, progress=not args.quiet)
        summary = write_run(result, out, plots=not args.no_plots)
        surface = wave_field_map(result) if args.wave_field or args.vtk else None
        if args.wave_field:
            write_wave_field(result, out, surface=surface)
        if args.vtk:
            write_vtk(result, out, surface=surface)
    if not args.quiet:
        print(text_summary(summary))
        # a windowed pass-by writes no solution file (its Exudyn system changes from chunk to chunk)
        wrote_solution = (Path(args.out) / "passby.sol").is_file()
        print(f"wrote {args.out}/summary.json, signals.csv" + ("" if args.no_plots else ", figures")
              + (", passby.sol" if wrote_solution else "") + (", vtk/" if args.vtk else "")
              + (" (viewing: see README, 'Visualisation and export')" if args.vtk or wrote_solution else ""))


# -- urva receptance -------------------------------------------------------

def _add_receptance(commands, common) -> None:
    p = commands.add_parser(
        "receptance", parents=[common],
        help="direct vertical track receptance (eq. 1) and mobility, static stiffness and peaks",
        description="Receptance of the track of a track or scenario file (the built-in default "
                    "scenario when none is given): receptance.csv, mobility.csv, summary.json, receptance.png. "
                    "Either rail theory ([rail] theory), viscous or hysteretic damping (loss factors).")
    p.add_argument("model", nargs="?", help="track or scenario TOML (default: the built-in haeren_t2000.toml)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--position", choices=("sleeper", "midspan"), default="sleeper",
                   help="where receptance.csv is taken: above the middle sleeper (default) or mid-span")
    p.add_argument("--fmin", type=float, default=10.0, help="lowest frequency, Hz (default 10)")
    p.add_argument("--fmax", type=float, default=2000.0, help="highest frequency, Hz (default 2000)")
    p.add_argument("--points", type=int, default=None,
                   help="number of log-spaced frequencies (default: 400 per decade)")
    p.add_argument("--method", choices=("exudyn", "periodic"), default="exudyn",
                   help="exudyn: the finite Exudyn track (default); periodic: the infinite periodically "
                        "supported rail, semi-analytic (Green's function and Floquet periodicity)")
    p.add_argument("--absorbing-ends", type=float, default=0.0, metavar="M",
                   help="exudyn method: absorb the waves over this length at each rail end (m; default 0, off)")
    p.add_argument("--sleepers", type=int, default=None,
                   help="extend a regular track to this many sleepers (default: the scenario's "
                        "receptance.sleeper_count, 80: free of end reflections above 600 Hz)")
    p.add_argument("--as-given", action="store_true", help="use the track exactly as given (no extension)")
    p.set_defaults(func=_run_receptance)


def _frequency_range(fmin: float, fmax: float, points: int | None = None):
    from .errors import InputError
    if not 0 < fmin < fmax:
        raise InputError("need 0 < --fmin < --fmax", field="--fmin/--fmax", value=(fmin, fmax))
    if points is not None and points < 2:
        raise InputError("must be at least 2", field="--points", value=points)
    from .track_receptance import default_frequencies_hz
    return default_frequencies_hz(fmin, fmax, points=points)


def _run_receptance(args) -> None:
    from .errors import InputError
    from .files import atomic_output_dir, write_csv, write_json
    from .track_receptance import (linearise_track, plot_receptance, receptance, static_stiffness_n_per_m,
                             track_for_receptance)
    from .scenario import load_track_or_scenario

    track, sleeper_count = load_track_or_scenario(args.model)
    if args.sleepers is not None:
        if args.sleepers < 2:
            raise InputError("must be at least 2", field="--sleepers", value=args.sleepers)
        sleeper_count = args.sleepers
    if not args.absorbing_ends >= 0:
        raise InputError("must be >= 0", field="--absorbing-ends", value=args.absorbing_ends)
    frequency_hz = _frequency_range(args.fmin, args.fmax, args.points)
    if args.method == "periodic":
        from .receptance_periodic import periodic_receptance, periodic_static_stiffness_n_per_m
        curves = {pos: periodic_receptance(track, frequency_hz, pos) for pos in ("sleeper", "midspan")}
        stiffness = {pos: periodic_static_stiffness_n_per_m(track, pos) for pos in ("sleeper", "midspan")}
        used, reason = track, "the infinite periodic track (Floquet); static stiffness at 0.1 Hz"
    else:
        used = track if args.as_given else track_for_receptance(track, sleeper_count)
        if len(used.supports) == len(track.supports):
            reason = "the track as given"
        else:
            reason = (f"the regular track extended to {len(used.supports)} sleepers so that waves reflected "
                      "at the free rail ends do not disturb the receptance above ~600 Hz")
        if args.absorbing_ends:
            reason += f", with absorbing rail ends over {args.absorbing_ends:g} m"
        linear = linearise_track(used, absorbing_ends_m=args.absorbing_ends)
        curves = {pos: receptance(linear, frequency_hz, pos) for pos in ("sleeper", "midspan")}
        stiffness = {pos: static_stiffness_n_per_m(linear, pos) for pos in ("sleeper", "midspan")}
    chosen = curves[args.position]
    summary = {
        "position": args.position,
        "position_m": chosen.position_m,
        "peaks_hz": chosen.peaks_hz(),
        "peaks_midspan_hz": curves["midspan"].peaks_hz(),
        "peaks_sleeper_hz": curves["sleeper"].peaks_hz(),
        "static_stiffness_n_per_m": stiffness[args.position],
        "static_stiffness_sleeper_n_per_m": stiffness["sleeper"],
        "sleeper_count": None if args.method == "periodic" else len(used.supports),
        "sleeper_count_reason": reason,
        "frequency_range_hz": [args.fmin, args.fmax],
        "track": track.source,
    }
    summary.update(_receptance_model_keys(track, args))
    with atomic_output_dir(args.out) as out:
        write_csv(out / "receptance.csv", chosen.columns())
        write_csv(out / "mobility.csv", chosen.mobility_columns())
        write_json(out / "summary.json", summary)
        title = ("Direct vertical receptance, infinite periodic track" if args.method == "periodic" else
                 f"Direct vertical receptance, {len(used.supports)} sleepers")
        plot_receptance(list(curves.values()), out / "receptance.png", title=title)
    if not args.quiet:
        print(f"track: {track.source} ({reason})")
        if "rail_theory" in summary:
            print(f"model: {summary['rail_theory']}; {summary['damping']}; method {args.method}")
        print(f"static stiffness above a sleeper: {summary['static_stiffness_sleeper_n_per_m'] / 1e6:.2f} MN/m")
        print("peaks above a sleeper: " + ", ".join(f"{f:.0f} Hz" for f in summary["peaks_sleeper_hz"]))
        print("peaks at mid-span:     " + ", ".join(f"{f:.0f} Hz" for f in summary["peaks_midspan_hz"]))
        print(f"wrote {args.out}/receptance.csv, mobility.csv, summary.json, receptance.png")


def _receptance_model_keys(track, args) -> dict:
    """summary.json keys naming the model, present when it is not the paper's (Euler-Bernoulli rail, viscous
    dampers, the finite Exudyn track without absorbing ends)."""
    if (track.rail.theory == "euler_bernoulli" and not track.has_loss_factors and args.method == "exudyn"
            and not args.absorbing_ends):
        return {}
    return {"method": args.method, "rail_theory": track.rail.describe(), "damping": track.damping_description(),
            "absorbing_ends_m": args.absorbing_ends}


# -- urva identify-track -----------------------------------------------------

def _add_identify_track(commands, common) -> None:
    p = commands.add_parser(
        "identify-track", parents=[common],
        help="fit railpad and ballast stiffness and damping to a measured receptance",
        description="Bounded least-squares fit of k_pad, c_pad, k_ballast, c_ballast (and optionally "
                    "the sleeper mass) to a measured receptance CSV "
                    "(frequency_hz,magnitude_m_per_n[,phase_rad]).")
    p.add_argument("measured", help="measured receptance CSV")
    p.add_argument("--track", default=None, help="track or scenario TOML with the starting values "
                                                 "(default: the built-in scenario's track)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--position", choices=("sleeper", "midspan"), default="sleeper",
                   help="where the receptance was measured (default: above a sleeper)")
    p.add_argument("--fit-mass", action="store_true", help="fit the sleeper mass as well")
    p.add_argument("--sleepers", type=int, default=None, help="sleepers of the model track (default 80)")
    p.set_defaults(func=_run_identify_track)


def _run_identify_track(args) -> None:
    from .files import atomic_output_dir, atomic_write_text, write_json
    from .identify import identify_track, read_receptance_csv
    from .track_receptance import plot_receptance, track_for_receptance
    from .scenario import load_track_or_scenario

    measured = read_receptance_csv(args.measured)
    track, sleeper_count = load_track_or_scenario(args.track)
    if args.sleepers is not None:
        sleeper_count = args.sleepers
    result = identify_track(measured, track_for_receptance(track, sleeper_count), position=args.position,
                            fit_sleeper_mass=args.fit_mass, progress=not args.quiet)
    with atomic_output_dir(args.out) as out:
        write_json(out / "identified.json", result.summary())
        atomic_write_text(out / "identified_track.toml", result.track_toml())
        plot_receptance([result.fitted], out / "identified.png", measured=measured,
                        title="Track identification: measured and fitted receptance")
    if not args.quiet:
        print(result.text())
        print(f"wrote {args.out}/identified.json, identified_track.toml, identified.png")


# -- urva models ---------------------------------------------------------------

def _add_models(commands, common) -> None:
    p = commands.add_parser(
        "models", parents=[common], help="list the built-in parameter files, or copy them out for editing",
        description="List the built-in parameter files (track, soil, vehicles, the default scenario) with "
                    "where they are installed; --copy DIR copies them into DIR, where a scenario still "
                    "finds its part files.")
    p.add_argument("--copy", metavar="DIR", default=None, help="copy every built-in file into DIR")
    p.set_defaults(func=_run_models)


def _run_models(args) -> None:
    from .builtin import builtin_dir, builtin_files, copy_builtin
    if args.copy is not None:
        copied = copy_builtin(args.copy)
        if not args.quiet:
            print(f"copied {len(copied)} files into {args.copy}: {', '.join(p.name for p in copied)}")
        return
    files = builtin_files()
    width = max(len(f.name) for f in files)
    print(f"built-in parameter files ({builtin_dir()}):")
    for f in files:
        print(f"  {f.name:{width}s}  {f.description}")


def main(argv: list[str] | None = None) -> int:
    """The ``urva`` command: parse ``argv`` (default: ``sys.argv[1:]``), run, return the exit code.

    Warnings (an unused CSV column, a coarse soil mesh) are printed as one line each,
    ``urva COMMAND: warning: ...``.  Errors are one line on stderr, never a
    traceback: ``urva COMMAND: error: ...`` for bad input,
    ``urva COMMAND: solver error: ...`` for a solver that fails on valid input.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after ``urva`` (None: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code: 0 done, 2 bad input (:class:`~urva_exudyn.errors.UrvaError`),
        3 solver failure (:class:`~urva_exudyn.errors.SolverError`), 130
        interrupted (Ctrl-C; a sweep or a diagnosis resumes when run again).  argparse's own
        usage errors exit with code 2 through ``SystemExit``.
    """
    parser = _build_parser()
    args = parser.parse_args(argv)
    import warnings

    def one_line(message, category, filename, lineno, file=None, line=None):
        print(f"urva {args.command}: warning: {message}", file=sys.stderr)

    try:
        with warnings.catch_warnings():
            warnings.showwarning = one_line
            args.func(args)
    except SolverError as exc:
        print(f"urva {args.command}: solver error: {exc}", file=sys.stderr)
        return 3
    except UrvaError as exc:
        print(f"urva {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        resume = "; run it again to resume" if args.command in ("sweep", "diagnose") else ""
        print(f"urva {args.command}: interrupted{resume}", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
