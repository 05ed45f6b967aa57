"""Scenarios: one TOML file that names the track, vehicle and soil and sets the run's conditions.

A scenario (``models/haeren_t2000.toml`` is the built-in default) refers to
part files by relative path or holds them inline::

    track = "haeren_track.toml"          # or an inline [track] table

    [conditions]                         # the keys of a measurement's [conditions]
    speed_m_s = 10.0
    ...

Any value of the merged scenario, part files included, can be overridden
with a dotted key (``conditions.speed_m_s=8.3``, ``track.supports.k_pad_n_per_m=1.2e8``),
as the command line's ``--set`` does.  Unknown keys and values of the wrong
type are errors that name ``--set``, the key and what is allowed.
"""
from __future__ import annotations

import copy
import dataclasses
import difflib
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError
from .irregularity import profile_from_table
from .passby import PassBySettings, passby_settings_from_table
from .rail_profile import ProfileSum, RailProfile, SmoothRail, step_profile
from .soil import LayeredSoil, Soil, ground_model, soil_from_table
from .tomlio import ReadContext, Table, read_toml
from .track_data import Track, load_track, track_from_table
from .vehicle_data import Vehicle
from .vehicle_file import vehicle_from_table

__all__ = ["PARTS", "DEFAULT_RECEIVER_DISTANCES_M", "Conditions", "Receiver", "SoilModel", "Scenario",
           "conditions_from_table", "soil_model_from_table", "default_scenario_path", "parse_overrides",
           "load_scenario", "load_track_or_scenario", "off_track_problem"]

#: the part files a scenario can name (a relative path, or an inline table)
PARTS = ("track", "vehicle", "soil")


@dataclass(frozen=True)
class Conditions:
    """The conditions of one run (a measurement's ``[conditions]``).

    Attributes
    ----------
    speed_m_s : float
        Vehicle speed (m/s), >= 0.
    tyre_stiffness_n_per_m : float
        Radial stiffness of the motor wheel's resilient tyre (N/m); 1.45e8 is the
        nominal tyre of the paper, 1.3e7 its resilient variant.
    step_height_m : float
        Height of the rail-head step (m), -0.05 to 0.05; positive: the rail rises.
    step_length_m : float
        Length over which the step rises (m), >= 0 (0: a sharp step).
    step_position_m : float
        Position of the step along the track (m), on the sleeper grid.
    wheel_radius_m : float
        Wheel rolling radius (m), the one source of this default.
    """

    speed_m_s: float = 10.0
    tyre_stiffness_n_per_m: float = 1.45e8
    step_height_m: float = 0.001
    step_length_m: float = 0.005
    step_position_m: float = 7.2
    wheel_radius_m: float = 0.34


def conditions_from_table(table: Table, base: Conditions | None = None) -> Conditions:
    """Read a ``[conditions]`` table.

    Parameters
    ----------
    table : urva_exudyn.tomlio.Table
        The ``[conditions]`` table (keys of :class:`Conditions`).
    base : Conditions, optional
        Values for the keys the table does not give (default: :class:`Conditions`'s defaults).

    Returns
    -------
    Conditions

    Raises
    ------
    InputError
        An unknown key, or a value out of its range (named with file and line).
    """
    base = base or Conditions()
    values = {
        "speed_m_s": table.number("speed_m_s", base.speed_m_s, minimum=0.0),
        "tyre_stiffness_n_per_m": table.positive("tyre_stiffness_n_per_m", base.tyre_stiffness_n_per_m),
        "step_height_m": table.number("step_height_m", base.step_height_m, minimum=-0.05, maximum=0.05),
        "step_length_m": table.nonnegative("step_length_m", base.step_length_m),
        "step_position_m": table.number("step_position_m", base.step_position_m),
        "wheel_radius_m": table.positive("wheel_radius_m", base.wheel_radius_m),
    }
    table.finish()
    return Conditions(**values)


@dataclass(frozen=True)
class Receiver:
    """A point on the ground surface where the ground velocity is computed.

    Attributes
    ----------
    name : str
        Channel name in ``signals.csv`` (default ``ground_vel_z_<y>m``).
    x_m : float
        Position along the track (m).
    y_m : float
        Distance from the track centreline (m); more than half a sleeper length.
    """

    name: str
    x_m: float
    y_m: float


@dataclass(frozen=True)
class SoilModel:
    """How the soil stage is computed (the scenario's ``[soil_model]`` table).

    Attributes
    ----------
    frequency_max_hz : float
        Upper frequency of the soil stage (Hz); the paper's figures stop at 500 Hz.
    green : {"paper", "exact"}
        Green's function of a homogeneous soil: the paper's approximation (eq. 4,
        Table 1) or Lamb's exact problem.  A layered soil has its own.
    coupling : bool
        Sleepers interact through the soil (the paper leaves it out).
    sleeper_force_factor : float
        Force onto the sleeper per ballast force (1: the one-rail force, as the paper reads).
    self_term : {"paper", "cell"}
        A subdisk's own compliance: the paper's disk, or its rectangle's.
    richardson : bool
        Extrapolate the subdisk mesh to zero cell size.
    """

    frequency_max_hz: float = 500.0   # the paper's figures are band-limited to 500 Hz
    green: str = "paper"              # "paper": eq. 4 and Table 1; "exact": Lamb's problem (beyond the paper);
                                      # a layered soil file always has its own (layered) Green's function
    coupling: bool = False            # sleepers interacting through the soil (the paper leaves it out)
    sleeper_force_factor: float = 1.0  # force onto the sleeper per ballast force (1: the one-rail force, as the paper reads)
    self_term: str = "paper"          # "cell": a subdisk's own compliance from its rectangle (beyond the paper)
    richardson: bool = False          # extrapolate the subdisk mesh to zero cell size (mesh-converged)

    def ground(self, soil):
        """The soil model of these options for ``soil``.

        Parameters
        ----------
        soil : urva_exudyn.soil.Soil or urva_exudyn.soil.LayeredSoil
            The ground; ``green`` applies to a homogeneous soil, a layered one
            has its own Green's function.

        Returns
        -------
        urva_exudyn.soil.GroundModel
        """
        green = None if isinstance(soil, LayeredSoil) else self.green
        return ground_model(soil, green, self_term=self.self_term, richardson=self.richardson,
                            coupling=self.coupling)


def soil_model_from_table(table: Table) -> SoilModel:
    """Read a ``[soil_model]`` table.

    Parameters
    ----------
    table : urva_exudyn.tomlio.Table
        The table (keys of :class:`SoilModel`; missing keys keep the defaults).

    Returns
    -------
    SoilModel
    """
    d = SoilModel()
    model = SoilModel(frequency_max_hz=table.positive("frequency_max_hz", d.frequency_max_hz),
                      green=table.string("green", d.green, choices=("paper", "exact")),
                      coupling=table.boolean("coupling", d.coupling),
                      sleeper_force_factor=table.positive("sleeper_force_factor", d.sleeper_force_factor),
                      self_term=table.string("self_term", d.self_term, choices=("paper", "cell")),
                      richardson=table.boolean("richardson", d.richardson))
    table.finish()
    return model


@dataclass(frozen=True)
class Scenario:
    """Everything one run needs, in SI units, checked on load (:func:`load_scenario`).

    Attributes
    ----------
    track : urva_exudyn.track_data.Track
        Rail and sleeper supports.
    vehicle : urva_exudyn.vehicle_data.Vehicle
        Bodies, suspensions and contact wheels.
    soil : urva_exudyn.soil.Soil or urva_exudyn.soil.LayeredSoil
        The ground.
    conditions : Conditions
        Speed, tyre, step and wheel radius.
    simulation : urva_exudyn.passby.PassBySettings
        Time steps and record span of the pass-by.
    irregularities : tuple of urva_exudyn.rail_profile.RailProfile
        Rail-head profiles besides the step (``[[irregularity]]``).
    receivers : tuple of Receiver
        Ground points.
    receptance_sleepers : int or None
        Sleepers of the track used for receptance work (None: as given).
    source : str
        The scenario file read.
    soil_model : SoilModel
        How the soil stage is computed.
    """

    track: Track
    vehicle: Vehicle
    soil: Soil | LayeredSoil
    conditions: Conditions
    simulation: PassBySettings
    irregularities: tuple[RailProfile, ...]   # besides the step
    receivers: tuple[Receiver, ...]
    receptance_sleepers: int | None
    source: str
    soil_model: SoilModel = SoilModel()

    def rail_profile(self) -> RailProfile:
        """The rail-head geometry: the step of ``[conditions]`` plus every ``[[irregularity]]``."""
        c = self.conditions
        parts = [p for p in (step_profile(c.step_position_m, c.step_height_m, c.step_length_m),
                             *self.irregularities) if not isinstance(p, SmoothRail)]
        if not parts:
            return SmoothRail()
        return parts[0] if len(parts) == 1 else ProfileSum(tuple(parts))

    def with_conditions(self, **values) -> "Scenario":
        """A copy with some conditions replaced.

        Parameters
        ----------
        **values
            New values for fields of :class:`Conditions` (SI units, e.g. ``speed_m_s=8.3``).

        Returns
        -------
        Scenario
        """
        return dataclasses.replace(self, conditions=dataclasses.replace(self.conditions, **values))


def default_scenario_path() -> Path:
    """The path of the built-in default scenario (Haeren track and soil, T2000 bogie, 1 mm x 5 mm step).

    Returns
    -------
    pathlib.Path
    """
    from .builtin import DEFAULT_SCENARIO_NAME, builtin_path
    return builtin_path(DEFAULT_SCENARIO_NAME)


def parse_overrides(items: list[str] | None) -> dict[str, object]:
    """Parse ``--set`` items: ``["a.b=1.5", "c=text"]`` -> ``{"a.b": 1.5, "c": "text"}``.

    Parameters
    ----------
    items : list of str or None
        ``KEY=VALUE`` items with dotted keys; values are TOML literals (numbers,
        true/false, "strings", [lists]) and fall back to plain strings.

    Returns
    -------
    dict
        Dotted key -> value.

    Raises
    ------
    InputError
        An item without ``=`` or without a key.
    """
    overrides: dict[str, object] = {}
    for item in items or ():
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise InputError("must be KEY=VALUE with a dotted key, e.g. conditions.speed_m_s=8.3",
                             source="--set", value=item)
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        overrides[key] = value
    return overrides


def load_scenario(path: str | Path | None = None, overrides: dict[str, object] | list[str] | None = None
                  ) -> Scenario:
    """Read a scenario file and apply overrides.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The scenario TOML; None: the built-in default (:func:`default_scenario_path`).
    overrides : dict or list of str, optional
        Values to replace, by dotted key (``{"conditions.speed_m_s": 8.3}``) or as
        ``--set`` items (``["conditions.speed_m_s=8.3"]``).  A part key given a
        string (``vehicle="t2000_tram.toml"``) reads that part file instead.

    Returns
    -------
    Scenario

    Raises
    ------
    InputError
        A file that cannot be read, an unknown key (with the closest known
        keys), or a value of the wrong type or out of range.
    """
    path = Path(path) if path is not None else default_scenario_path()
    if isinstance(overrides, list):
        overrides = parse_overrides(overrides)
    overrides = dict(overrides or {})
    # a part replaced by another file (--set vehicle="t2000_tram.toml"): read that file instead
    part_files = {k: overrides.pop(k) for k in PARTS if isinstance(overrides.get(k), str)}
    tree, texts = _read_tree(path, part_files)
    if overrides:
        allowed = _parse(tree, texts, path, ReadContext()).accessed  # every key the loader knows
        for key in overrides:
            if re.sub(r"\[[^\]]*\]", "", key) not in allowed:
                close = difflib.get_close_matches(key, sorted(allowed), n=3, cutoff=0.6)
                hint = f"did you mean {' or '.join(close)}?" if close else \
                    "allowed: the keys of the scenario and its part files, dotted, e.g. conditions.speed_m_s"
                raise InputError(f"unknown scenario key ({hint})", source="--set", field=key)
        resolved = {_set_dotted(tree, key, value) for key, value in overrides.items()}
    else:
        resolved = set()
    return _parse(tree, texts, path, ReadContext(resolved)).scenario


def _read_tree(path: Path, part_files: dict[str, str] | None = None) -> tuple[dict, dict[str, tuple[str, str]]]:
    """The scenario as one nested dict, part files inlined; texts[part] = (file, text) for messages.

    ``part_files`` replaces part file names (relative to the scenario file, or absolute)."""
    data, text = read_toml(path)
    texts = {"": (str(path), text)}
    for part, file_name in (part_files or {}).items():
        data[part] = file_name
    for part in PARTS:
        if isinstance(data.get(part), str):
            part_path = (path.parent / data[part]).resolve()
            data[part], part_text = read_toml(part_path)
            texts[part] = (str(part_path), part_text)
    return data, texts


class _Parsed:
    def __init__(self, scenario: Scenario, accessed: set[str]):
        self.scenario, self.accessed = scenario, accessed


def _parse(tree: dict, texts: dict, path: Path, context: ReadContext) -> _Parsed:
    tree = copy.deepcopy(tree)
    source, text = texts[""]
    root = Table(tree, source, "", text, 0, context)

    def part_table(name: str) -> Table:
        value = root.raw(name)
        if name in texts:
            part_source, part_text = texts[name]
            return context.sub_table(value, part_source, name, part_text)
        return root.table(name, required=True)

    track_table = part_table("track")
    track = track_from_table(track_table)
    track_table.finish()
    vehicle_table = part_table("vehicle")
    vehicle = vehicle_from_table(vehicle_table)
    vehicle_table.finish()
    soil = soil_from_table(part_table("soil"))
    conditions = conditions_from_table(root.table("conditions"))
    simulation = passby_settings_from_table(root.table("simulation"))
    irregularities = tuple(profile_from_table(t) for t in root.tables("irregularity"))
    receivers = _receivers(root, conditions, track)
    soil_model = soil_model_from_table(root.table("soil_model"))
    rec = root.table("receptance")
    sleepers = rec.integer("sleeper_count", 80, minimum=2, maximum=2000)
    rec.finish()
    root.finish()
    scenario = Scenario(track=track, vehicle=vehicle, soil=soil, conditions=conditions, simulation=simulation,
                        irregularities=irregularities, receivers=receivers, receptance_sleepers=sleepers,
                        source=str(path), soil_model=soil_model)
    return _Parsed(scenario, context.accessed)


#: receivers when a scenario names none: 2 m and 8 m from the track, opposite the step (Figures 12-13)
DEFAULT_RECEIVER_DISTANCES_M = (2.0, 8.0)


def _receivers(root: Table, conditions: Conditions, track: Track) -> tuple[Receiver, ...]:
    tables = root.tables("receiver")
    if not tables:
        return tuple(Receiver(f"ground_vel_z_{y:g}m", conditions.step_position_m, y)
                     for y in DEFAULT_RECEIVER_DISTANCES_M)
    receivers = []
    for t in tables:
        y = t.number("y_m")
        x = t.number("x_m", conditions.step_position_m)
        name = t.string("name", f"ground_vel_z_{y:g}m")
        problem = off_track_problem(track, y)
        if problem:
            raise t.error("y_m", problem, y)
        t.finish()
        receivers.append(Receiver(name, x, y))
    names = [r.name for r in receivers]
    if len(set(names)) != len(names):
        raise root.error("receiver", f"receiver names must be unique, got {names}")
    return tuple(receivers)


def off_track_problem(track: Track, y_m: float) -> str | None:
    """Why a ground point cannot be a receiver (it lies on the track), or None.

    The soil model's receivers lie on the ground surface beside the sleepers:
    more than half a sleeper length from the track centreline.

    Parameters
    ----------
    track : urva_exudyn.track_data.Track
        The track (its sleeper length).
    y_m : float
        Distance of the point from the track centreline (m).

    Returns
    -------
    str or None
        The reason, or None when the point is a valid receiver.
    """
    half = track.sleeper_length_m / 2
    if abs(y_m) <= half:
        return f"lies on the track: a ground point must be more than half a sleeper length ({half:g} m) from the centreline"
    return None


def _set_dotted(tree: dict, key: str, value) -> str:
    """Set ``tree[a][b]...`` for ``a.b...``; ``name[i]`` or ``name[label]`` picks an entry of an
    array of tables by index or by its ``name``.  Returns the key with indices (for messages)."""
    node = tree
    parts = key.split(".")
    resolved = []
    for n, part in enumerate(parts):
        match = re.fullmatch(r"([^\[\]]+)\[([^\[\]]+)\]", part)
        last = n == len(parts) - 1
        if match:
            name, selector = match.groups()
            entries = node.get(name) if isinstance(node, dict) else None
            if not isinstance(entries, list):
                raise InputError("does not name an array of tables ([[...]])", source="--set", field=key)
            if selector.isdigit():
                index = int(selector)
            else:
                names = [e.get("name") for e in entries]
                if selector not in names:
                    raise InputError(f"no entry named {selector!r} in {name} (have {', '.join(map(str, names))})",
                                     source="--set", field=key)
                index = names.index(selector)
            if not 0 <= index < len(entries):
                raise InputError(f"index out of range: {name} has {len(entries)} entries", source="--set", field=key)
            resolved.append(f"{name}[{index}]")
            if last:
                entries[index] = value
            else:
                node = entries[index]
            continue
        resolved.append(part)
        if last:
            if not isinstance(node, dict):
                raise InputError("does not name a table entry", source="--set", field=key)
            node[part] = value
        else:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise InputError("does not name a table entry", source="--set", field=key)
    return ".".join(resolved)


def load_track_or_scenario(path: str | Path | None) -> tuple[Track, int | None]:
    """The track of a track file or of a scenario.

    Parameters
    ----------
    path : str or pathlib.Path or None
        A track file (``[rail]``, ``[supports]``) or a scenario; None: the default scenario.

    Returns
    -------
    track : urva_exudyn.track_data.Track
    sleepers : int or None
        The sleeper count to use for receptance work (None: as given).

    Raises
    ------
    InputError
        A file that is neither a track file nor a scenario.
    """
    if path is None:
        scenario = load_scenario(None)
        return scenario.track, scenario.receptance_sleepers
    data, _ = read_toml(path)
    if "track" in data:
        scenario = load_scenario(path)
        return scenario.track, scenario.receptance_sleepers
    if "supports" not in data:
        raise InputError("is neither a track file ([rail], [supports]) nor a scenario (track = ...)",
                         source=str(path))
    from .track_receptance import RECEPTANCE_SLEEPERS
    return load_track(path), RECEPTANCE_SLEEPERS
