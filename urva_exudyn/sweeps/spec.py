"""The sweep file: its cases, their stable ids and the scenario hash (see :mod:`urva_exudyn.sweeps`)."""
from __future__ import annotations

import contextlib
import hashlib
import importlib
import itertools
import json
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..tomlio import Table

__all__ = ["DEFAULT_FUNCTION", "RESERVED_COLUMNS", "Case", "SweepSpec", "canonical_json", "case_id",
           "scenario_hash", "resolve_function", "load_sweep"]

#: the case function of a sweep file without ``[sweep] function``
DEFAULT_FUNCTION = "urva_exudyn.job:run_case"
#: table columns that a parameter or a result may not be called
RESERVED_COLUMNS = ("case_id", "status")


# -- the sweep definition ------------------------------------------------------

@dataclass(frozen=True)
class Case:
    """One parameter combination: its position in the sweep definition, its id and overrides.

    Attributes
    ----------
    index : int
        Its position among the sweep's cases (0-based, in the order of the sweep definition).
    case_id : str
        Its stable id, 16 hex digits (:func:`case_id`).
    overrides : dict
        Dotted scenario key -> value, as ``urva run --set`` takes them.
    """

    index: int
    case_id: str
    overrides: dict


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep file: where things are, which function, and the cases in order.

    Attributes
    ----------
    source : pathlib.Path
        The sweep file.
    name : str
        The sweep's name (``[sweep] name``, default the file stem).
    scenario : pathlib.Path
        The absolute path of the base scenario.
    scenario_hash : str
        Its hash, 64 hex digits (:func:`scenario_hash`).
    output : pathlib.Path
        The output folder.
    function : str
        The case function, ``"module:function"``.
    parameters : tuple of str
        The dotted keys that vary, in the order of the table's columns.
    cases : tuple of Case
        Every case, in the order of the sweep definition.
    """

    source: Path
    name: str
    scenario: Path
    scenario_hash: str
    output: Path
    function: str
    parameters: tuple[str, ...]
    cases: tuple[Case, ...]


def canonical_json(value) -> str:
    """The canonical JSON text used for hashing: sorted keys, no spaces, ASCII, no NaN.

    Parameters
    ----------
    value : object
        A JSON-serialisable value (dicts, lists, strings, numbers, booleans, None).

    Returns
    -------
    str
        ``json.dumps`` with sorted keys, separators ``(",", ":")`` and ASCII only.

    Raises
    ------
    TypeError
        When ``value`` holds something JSON cannot write (a date, a set).
    ValueError
        When it holds NaN or an infinity.
    """
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def case_id(scenario_hash: str, overrides: Mapping) -> str:
    """The stable id of a case: 16 hex digits of SHA-256 of its canonical JSON (see module doc).

    Parameters
    ----------
    scenario_hash : str
        The scenario's hash (:func:`scenario_hash`).
    overrides : Mapping
        Dotted scenario key -> value of the case.

    Returns
    -------
    str
        The first 16 hex digits of the SHA-256 of
        ``{"overrides": {...}, "scenario": scenario_hash}`` in canonical JSON.
    """
    text = canonical_json({"overrides": dict(overrides), "scenario": scenario_hash})
    return hashlib.sha256(text.encode("ascii")).hexdigest()[:16]


def scenario_hash(path: str | Path) -> str:
    """SHA-256 of a scenario file and of every file it names by a relative path (recursively
    through ``.toml`` files), in a canonical order.

    Every string value of a TOML file that is the relative path of an
    existing file (from that TOML file's folder) is a part file; the hash is
    that of the canonical JSON of {relative label: SHA-256 of the file's bytes}.
    So it changes with the content of any of these files, not with where
    they are.

    Parameters
    ----------
    path : str or pathlib.Path
        The scenario file.

    Returns
    -------
    str
        64 hex digits.

    Raises
    ------
    OSError
        When the scenario file cannot be read.
    """
    path = Path(path).resolve()
    digests: dict[str, str] = {}

    def visit(file: Path, label: str) -> None:
        if label in digests:
            return
        data = file.read_bytes()
        digests[label] = hashlib.sha256(data).hexdigest()
        if file.suffix != ".toml":
            return
        try:
            tree = tomllib.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, tomllib.TOMLDecodeError):
            return
        for text in _strings(tree):
            target = (file.parent / text)
            with contextlib.suppress(OSError, ValueError):
                if text and not Path(text).is_absolute() and target.is_file():
                    visit(target.resolve(), f"{label}/{text}" if label else text)

    visit(path, "")
    return hashlib.sha256(canonical_json(digests).encode("ascii")).hexdigest()


def _strings(tree):
    if isinstance(tree, Mapping):
        for value in tree.values():
            yield from _strings(value)
    elif isinstance(tree, list):
        for value in tree:
            yield from _strings(value)
    elif isinstance(tree, str):
        yield tree


def _flatten(data: Mapping, prefix: str = "") -> list[tuple[str, object]]:
    """Nested TOML tables -> dotted keys, in file order."""
    items = []
    for key, value in data.items():
        dotted = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping):
            if not value:
                items.append((dotted, value))
            else:
                items.extend(_flatten(value, dotted))
        else:
            items.append((dotted, value))
    return items


def _check_value(table: Table, key: str, value, what: str):
    """Override values must survive canonical JSON (no dates, no NaN, no empty tables)."""
    if isinstance(value, Mapping):
        raise table.error(key, f"{what} must be a value (number, string, boolean or list), not a table",
                          value)
    try:
        canonical_json(value)
    except (TypeError, ValueError):
        raise table.error(key, f"{what} must be a number, string, boolean or list of them "
                               "(no dates, no inf/nan)", value) from None
    return value


def resolve_function(name: str) -> Callable:
    """``"module:function"`` -> the function (raises ImportError/AttributeError/ValueError).

    Parameters
    ----------
    name : str
        ``"module:function"``; the function part may be dotted (``"module:Class.method"``).

    Returns
    -------
    callable
        The function.

    Raises
    ------
    ValueError
        When ``name`` is not of the form ``module:function``.
    ImportError
        When the module cannot be imported.
    AttributeError
        When it has no such attribute.
    TypeError
        When the attribute is not callable.
    """
    module_name, sep, attribute = name.partition(":")
    if not sep or not module_name or not attribute:
        raise ValueError("must be 'module:function'")
    target = importlib.import_module(module_name)
    for part in attribute.split("."):
        target = getattr(target, part)
    if not callable(target):
        raise TypeError(f"{name} is not callable")
    return target


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and check a sweep file; expand its grid and cases (see module doc).

    Parameters
    ----------
    path : str or pathlib.Path
        The sweep file (``SWEEP.toml``); its ``scenario`` and ``output`` are
        relative to its folder.

    Returns
    -------
    SweepSpec
        The checked sweep, every case expanded with its id.

    Raises
    ------
    InputError
        Naming the file, the field and the value: unknown keys, a missing
        scenario file, an empty name or output, a case function that cannot
        be imported, an empty grid, a grid value that is not a non-empty list
        of distinct values, a value that is a table, a date or NaN, a key in
        both ``[grid]`` and a ``[[case]]``, no cases at all, a parameter
        called ``case_id`` or ``status``, or two identical cases.
    """
    path = Path(path)
    root = Table.from_file(path)
    base = path.resolve().parent
    scenario_text = root.string("scenario", None)
    settings = root.table("sweep")
    name = settings.string("name", path.stem)
    output = settings.string("output", f"{path.stem}_results")
    function = settings.string("function", DEFAULT_FUNCTION)
    settings.finish()
    grid_table = root.table("grid") if root.has("grid") else None
    case_tables = root.tables("case")
    root.finish()

    if scenario_text is None:
        from ..scenario import default_scenario_path
        scenario = default_scenario_path()
    else:
        scenario = (base / scenario_text).resolve()
        if not scenario.is_file():
            raise root.error("scenario", f"file not found ({scenario})", scenario_text)
    if not name.strip():
        raise settings.error("name", "must not be empty", name)
    if not output.strip():
        raise settings.error("output", "must name a folder", output)
    try:
        resolve_function(function)
    except Exception as exc:  # noqa: BLE001 - any import problem is the user's input
        raise settings.error("function", f"cannot load the case function ({type(exc).__name__}: {exc}); "
                                         "give 'module:function' importable here and on every worker",
                             function) from None

    grid: list[tuple[str, list]] = []
    if grid_table is not None:
        flat = _flatten(grid_table.data)
        for key in grid_table.data:
            grid_table.raw(key)
        if not flat:
            raise root.error("grid", "is empty: give at least one key = [values]")
        for key, values in flat:
            if not isinstance(values, list):
                raise grid_table.error(key, "must be a list of values (the grid axis), e.g. [5.0, 8.3]",
                                       values)
            if not values:
                raise grid_table.error(key, "must be a non-empty list of values", values)
            for value in values:
                _check_value(grid_table, key, value, "every grid value")
            texts = [canonical_json(value) for value in values]
            if len(set(texts)) < len(texts):
                repeated = next(v for i, v in enumerate(values) if texts[i] in texts[:i])
                raise grid_table.error(key, f"repeats the value {repeated!r}", values)
            grid.append((key, values))

    explicit: list[dict] = []
    for table in case_tables:
        flat = _flatten(table.data)
        for key in table.data:
            table.raw(key)
        overrides = {}
        for key, value in flat:
            _check_value(table, key, value, "a case value")
            if any(key == g for g, _ in grid):
                raise table.error(key, "is also a [grid] key: give each key in one place only", value)
            overrides[key] = value
        explicit.append(overrides)
    if grid_table is None and not case_tables:
        raise InputError("has no cases: give a [grid] of key = [values] and/or [[case]] tables",
                         source=str(path))

    parameters = list(dict.fromkeys([key for key, _ in grid] + [k for c in explicit for k in c]))
    for key in parameters:
        if key in RESERVED_COLUMNS:
            raise InputError(f"is the name of a table column ({', '.join(RESERVED_COLUMNS)})",
                             source=str(path), field=key)

    digest = scenario_hash(scenario)
    cases: list[Case] = []
    seen: dict[str, int] = {}
    grid_keys = [key for key, _ in grid]
    for fixed in explicit or [{}]:
        for point in itertools.product(*(values for _, values in grid)):
            overrides = {**fixed, **dict(zip(grid_keys, point))}
            cid = case_id(digest, overrides)
            if cid in seen:
                raise InputError(f"case {len(cases)} ({canonical_json(overrides)}) repeats case {seen[cid]}",
                                 source=str(path))
            seen[cid] = len(cases)
            cases.append(Case(len(cases), cid, overrides))
    return SweepSpec(source=path, name=name, scenario=scenario, scenario_hash=digest,
                     output=(base / output), function=function, parameters=tuple(parameters),
                     cases=tuple(cases))
