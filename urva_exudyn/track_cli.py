"""``urva decay-rate``: the vertical track decay rate (EN 15461) of a track or scenario file."""
from __future__ import annotations

__all__ = ["register"]


def register(commands, common) -> None:
    """Add ``urva decay-rate [MODEL.toml] --out DIR`` to the sub-parsers.

    The command writes ``tdr.csv`` (``band_hz``, ``tdr_db_per_m``), ``tdr.png``
    and ``summary.json`` (:func:`urva_exudyn.track_decay.track_decay_rate`).

    Parameters
    ----------
    commands : argparse._SubParsersAction
        The sub-parsers of the ``urva`` parser.
    common : argparse.ArgumentParser
        The parent parser of the options every command takes (``--quiet``).
    """
    p = commands.add_parser(
        "decay-rate", parents=[common], help="vertical track decay rate (EN 15461) in one-third-octave bands",
        description="Vertical track decay rate TDR = 4.343 / sum |A(x_n)/A(x_0)|^2 dx_n from the model's "
                    "transfer receptances along the rail, in one-third-octave bands: tdr.csv "
                    "(band_hz, tdr_db_per_m), tdr.png, summary.json. Either rail theory, viscous or "
                    "hysteretic damping.")
    p.add_argument("model", nargs="?", help="track or scenario TOML (default: the built-in haeren_t2000.toml)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--method", choices=("exudyn", "periodic"), default="exudyn",
                   help="exudyn: a finite Exudyn track laid long enough, with absorbing ends (default); "
                        "periodic: the infinite periodically supported rail")
    p.add_argument("--fmin", type=float, default=100.0, help="lowest band centre, Hz (default 100)")
    p.add_argument("--fmax", type=float, default=3150.0, help="highest band centre, Hz (default 3150)")
    p.add_argument("--max-distance", type=float, default=30.0,
                   help="farthest position from the force, m (default 30)")
    p.add_argument("--points-per-band", type=int, default=12,
                   help="frequencies each band is averaged over (default 12)")
    p.add_argument("--position", choices=("midspan", "sleeper"), default="midspan",
                   help="where the force acts (default: mid-span)")
    p.set_defaults(func=_run_decay_rate)


def _run_decay_rate(args) -> None:
    from .track_decay import plot_decay_rate, track_decay_rate
    from .files import atomic_output_dir, write_csv, write_json
    from .scenario import load_track_or_scenario

    track, _ = load_track_or_scenario(args.model)
    result = track_decay_rate(track, method=args.method, f_min_hz=args.fmin, f_max_hz=args.fmax,
                              max_distance_m=args.max_distance, points_per_band=args.points_per_band,
                              position=args.position)
    short = [float(b) for b, tail in zip(result.band_hz, result.tail_level_db) if tail > -20.0]
    summary = {
        "method": args.method,
        "rail_theory": track.rail.describe(),
        "damping": track.damping_description(),
        "source_position": args.position,
        "max_distance_m": float(result.distances_m[-1]),
        "band_hz": result.band_hz,
        "tdr_db_per_m": result.tdr_db_per_m,
        "tail_level_db": result.tail_level_db,
        "bands_cut_short_hz": short,
        "track": track.source,
    }
    with atomic_output_dir(args.out) as out:
        write_csv(out / "tdr.csv", result.columns())
        write_json(out / "summary.json", summary)
        plot_decay_rate([result], out / "tdr.png",
                        title=f"Vertical track decay rate ({track.rail.theory.replace('_', '-')}, {args.method})")
    if not args.quiet:
        print(f"track: {track.source}; {summary['rail_theory']}; {summary['damping']}; method {args.method}")
        print("  band (Hz)   TDR (dB/m)")
        for band, tdr in zip(result.band_hz, result.tdr_db_per_m):
            print(f"  {band:9g}   {tdr:10.3g}")
        if short:
            print(f"  bands {', '.join(f'{b:g}' for b in short)} Hz: the response {args.max_distance:g} m away is "
                  "within 20 dB of that at the force, so the sum is cut short and the TDR is too high "
                  "(raise --max-distance)")
        print(f"wrote {args.out}/tdr.csv, summary.json, tdr.png")
