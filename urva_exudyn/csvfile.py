"""The rules every CSV file the project reads obeys (measured signals, receptances, rail profiles).

A CSV file is

* UTF-8 text, with or without a byte-order mark, with LF or CRLF line ends;
  a file that is not UTF-8 text (a binary file, UTF-16, Latin-1) is refused;
* comma-separated: a file whose header is separated by ``;`` or tabs is
  refused with the separator named (use commas, and a decimal point);
* a header line naming the columns (the first line that is neither blank nor
  a comment), then one line per row; lines that are blank or start with
  ``#`` are skipped wherever they are; a name may be in double quotes;
* columns in any order; a column the reader does not use is ignored, and the
  ignored columns are named in one :class:`IgnoredColumnsWarning`;
* every data line has as many fields as the header (a last line with fewer
  fields is reported as a truncated last line), and every used field is a
  finite number (NaN and inf are refused, naming the column and the line).

A *time column* (``time_s`` of a measured record) must increase strictly and
be evenly sampled up to the precision it is printed with: loggers print the
time rounded, e.g. a 4096 Hz record to the microsecond has steps of 244 and
245 us.  The rate is fitted to the whole record (least squares of
t = t0 + k dt over all samples), and the record is accepted when some uniform
grid passes every printed time within an allowance of half a unit of the last
printed digit (the finest digit printed among the times of the same order of
magnitude: the decimals, or the exponent less the mantissa's decimals in
scientific notation), or 1e-3 of a step, whichever is larger.  The samples are
then put on the fitted grid t0 + k dt.  A time outside the allowance is refused,
naming the line and the value.

Every problem is an :class:`~urva_exudyn.errors.InputError` naming the file
and, where there is one, the line.
"""
from __future__ import annotations

import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError

__all__ = ["TIME_SPACING_TOLERANCE", "IgnoredColumnsWarning", "read_text", "CsvTable", "read_csv",
           "printed_quantum", "check_time_axis"]

#: a sample may lie this fraction of a step off the uniform grid whatever its printed precision
TIME_SPACING_TOLERANCE = 1e-3

#: separators that are refused, with the name the message gives them
_FOREIGN_SEPARATORS = {";": "';' (semicolons)", "\t": "tabs"}


class IgnoredColumnsWarning(UserWarning):
    """A CSV file has columns that the reader does not use (they are named in the message)."""


def read_text(path: str | Path) -> str:
    """The text of a UTF-8 file (a byte-order mark dropped); anything else is an InputError.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    str
        Its text, with the line ends as in the file.

    Raises
    ------
    InputError
        When the file is missing or unreadable, is UTF-16 (byte-order mark),
        holds NUL bytes, or is not valid UTF-8 (naming the line of the first
        bad byte).
    """
    source = str(path)
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise InputError("file not found", source=source) from None
    except OSError as exc:
        raise InputError(f"cannot read file ({exc.strerror})", source=source) from None
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise InputError("not a UTF-8 text file: it is UTF-16 (byte-order mark); save it as UTF-8 text",
                         source=source, line=1)
    nul = data.find(b"\x00")
    if nul >= 0:
        raise InputError("not a UTF-8 text file: it holds NUL bytes (a binary file?); give a CSV text file",
                         source=source, line=data.count(b"\n", 0, nul) + 1)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        byte = data[exc.start]
        raise InputError(f"not a UTF-8 text file: byte 0x{byte:02x} cannot be decoded (a binary file, or "
                         "text in another encoding such as Latin-1?); save it as UTF-8 text", source=source,
                         line=data.count(b"\n", 0, exc.start) + 1) from None


@dataclass(frozen=True)
class CsvTable:
    """A CSV file read by the rules of this module: the header and the data lines as text.

    Numbers are parsed per column on demand (:meth:`numbers`,
    :meth:`time_axis`), so unused columns are never parsed.  ``len(table)``
    is the number of data rows.

    Attributes
    ----------
    source : str
        The file's name, as errors quote it.
    names : tuple of str
        The column names of the header.
    header_line : int
        The header's line number (1-based).
    lines : numpy.ndarray
        The line number (1-based) of each data row.
    fields : list of str
        The fields of all rows, row after row: row ``i``, column ``j`` is
        ``fields[i * len(names) + j]``.
    """

    source: str
    names: tuple[str, ...]
    header_line: int
    lines: np.ndarray
    fields: list[str]

    def __len__(self) -> int:
        return len(self.lines)

    def texts(self, name: str) -> list[str]:
        """The fields of column ``name``, one per row.

        Parameters
        ----------
        name : str
            A column name of the header.

        Returns
        -------
        list of str
            The fields as text (unstripped), one per data row.
        """
        return self.fields[self.names.index(name)::len(self.names)]

    def error(self, problem: str, row: int | None = None, **what) -> InputError:
        """An InputError at data row ``row`` (the header line when None).

        Parameters
        ----------
        problem : str
            What is wrong and what is allowed.
        row : int, optional
            0-based data row; None for the header line.
        **what
            Further keywords of :class:`~urva_exudyn.errors.InputError`
            (``field``, ``value``, ``has_value``).

        Returns
        -------
        InputError
            The error, naming the file and the line, to be raised by the caller.
        """
        line = self.header_line if row is None else int(self.lines[row])
        return InputError(problem, source=self.source, line=line, **what)

    def require(self, names: Iterable[str], expected: str) -> None:
        """Refuse a file that lacks one of ``names`` (``expected`` describes the header).

        Parameters
        ----------
        names : iterable of str
            The columns the reader needs.
        expected : str
            The header the reader expects, for the message.

        Raises
        ------
        InputError
            Naming the first missing column and the header the file has.
        """
        for name in names:
            if name not in self.names:
                raise self.error(f"missing column {name!r} (the header has {', '.join(self.names)}; "
                                 f"expected {expected})")

    def warn_unused(self, used: Iterable[str], what: str) -> list[str]:
        """Warn once, naming the columns that are not in ``used`` (``what`` says why); returns them.

        Parameters
        ----------
        used : iterable of str
            The columns the reader uses.
        what : str
            Why the others are not used, for the message.

        Returns
        -------
        list of str
            The unused columns, in the header's order; an
            :class:`IgnoredColumnsWarning` names them when there are any.
        """
        used = set(used)
        unused = [n for n in self.names if n not in used]
        if unused:
            warnings.warn(f"{self.source}, line {self.header_line}: {what}, ignored: {', '.join(unused)}",
                          IgnoredColumnsWarning, stacklevel=2)
        return unused

    def numbers(self, name: str) -> np.ndarray:
        """Column ``name`` as finite floats; a non-number or NaN/inf names its line and column.

        Parameters
        ----------
        name : str
            A column name of the header.

        Returns
        -------
        numpy.ndarray
            The values, one per data row, in the column's unit.

        Raises
        ------
        InputError
            At the first field that is not a number, or is NaN or infinite.
        """
        texts = self.texts(name)
        try:
            values = np.array(texts, dtype=float)
        except ValueError:
            for row, text in enumerate(texts):
                try:
                    float(text)
                except ValueError:
                    raise self.error("is not a number", row, field=name, value=text.strip(),
                                     has_value=True) from None
            raise  # pragma: no cover - numpy refused a field that float() reads
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.argmax(bad))
            raise self.error("must be a finite number (NaN or inf found)", row, field=name,
                             value=texts[row].strip())
        return values

    def time_axis(self, name: str) -> np.ndarray:
        """Time column ``name`` on its uniform grid t0 + k dt, by the rule of :func:`check_time_axis`
        with the printed precision of the column (:func:`printed_quantum`), in s.

        Parameters
        ----------
        name : str
            The time column (e.g. ``"time_s"``).

        Returns
        -------
        numpy.ndarray
            The fitted uniform times, in s.

        Raises
        ------
        InputError
            At the first sample that is not a finite number, does not
            increase, or lies off the uniform grid beyond the allowance.
        """
        time_s = self.numbers(name)
        quantum = printed_quantum(self.texts(name), time_s)
        return check_time_axis(time_s, lambda problem, i: self.error(problem, i, field=name,
                                                                     value=float(time_s[i])),
                               quantum_s=quantum)


def read_csv(path: str | Path, expected: str) -> CsvTable:
    """Read a CSV file by the rules of this module (see the module's docstring).

    Parameters
    ----------
    path : str or Path
        The file.
    expected : str
        The header the reader expects, for the messages (e.g. ``"x_m,height_m"``).

    Returns
    -------
    CsvTable
        The header and the data rows, as text.

    Raises
    ------
    InputError
        When the file cannot be read as UTF-8 text (:func:`read_text`), is
        empty, is separated by semicolons or tabs, has an empty or duplicate
        column name, or has a data line whose field count differs from the
        header's (a short last line is reported as truncated).
    """
    source = str(path)
    numbered = [(number, line) for number, line in enumerate(read_text(path).split("\n"), start=1)
                if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        raise InputError(f"is empty: expected a header line {expected} and data rows", source=source)
    header_line, header = numbered[0]
    problem = _separator_problem(header)
    if problem:
        raise InputError(problem, source=source, line=header_line)
    names = tuple(_unquote(name.strip()) for name in header.split(","))
    for i, name in enumerate(names):
        if not name:
            raise InputError(f"column {i + 1} has an empty name", source=source, line=header_line)
        if names.index(name) != i:
            raise InputError("duplicate column name", source=source, line=header_line, value=name)
    rows = [line.rstrip("\r") for _, line in numbered[1:]]
    lines = np.array([number for number, _ in numbered[1:]], dtype=int)
    counts = np.array([line.count(",") + 1 for line in rows], dtype=int)
    wrong = np.flatnonzero(counts != len(names))
    if wrong.size:
        row = int(wrong[0])
        line = int(lines[row])
        if row == len(rows) - 1 and counts[row] < len(names):
            raise InputError(f"truncated last line: it has {counts[row]} of the header's {len(names)} fields "
                             "(was the file cut off?)", source=source, line=line)
        hint = _separator_problem(rows[row])
        raise InputError(f"has {counts[row]} fields, the header has {len(names)}" + (f"; {hint}" if hint else ""),
                         source=source, line=line)
    fields = ",".join(rows).split(",") if rows else []
    return CsvTable(source, names, header_line, lines, fields)


def _separator_problem(line: str) -> str | None:
    """Why ``line`` is not comma-separated (None when it is)."""
    commas = line.count(",")
    for separator, label in _FOREIGN_SEPARATORS.items():
        if line.count(separator) and line.count(separator) >= commas:
            return f"separated by {label}, not commas: use commas between the fields (and a decimal point)"
    return None


def _unquote(name: str) -> str:
    if len(name) >= 2 and name[0] == name[-1] == '"':
        return name[1:-1].strip()
    return name


# ---------------------------------------------------------------------------
# time columns


def printed_quantum(texts: list[str], values: np.ndarray) -> np.ndarray:
    """The unit of the last printed digit of each time, as the time column prints it, in s.

    A number's own last digit is 10^-decimals (``0.000244`` -> 1e-6), or
    10^(exponent - decimals of the mantissa) in scientific notation
    (``2.44141e-04`` -> 1e-9).  Formats that drop trailing zeros print ``1.5``
    for 1.500000, so each time gets the finest digit among the times of its
    order of magnitude (its decade); a zero gets the column's finest.

    Parameters
    ----------
    texts : list of str
        The printed times.
    values : numpy.ndarray
        The same times as numbers, in s.

    Returns
    -------
    numpy.ndarray
        The quantum of each time, in s.
    """
    own = np.array([_last_digit_unit(text) for text in texts])
    quantum = np.full(own.shape, own.min())
    nonzero = values != 0
    if nonzero.any():
        decades = np.floor(np.log10(np.abs(values[nonzero])))
        unique, which = np.unique(decades, return_inverse=True)
        finest = np.full(unique.shape, np.inf)
        np.minimum.at(finest, which, own[nonzero])
        quantum[nonzero] = finest[which]
    return quantum


def _last_digit_unit(text: str) -> float:
    mantissa, _, exponent = text.strip().lower().partition("e")
    dot = mantissa.find(".")
    decimals = len(mantissa) - dot - 1 if dot >= 0 else 0
    return 10.0 ** ((int(exponent) if exponent else 0) - decimals)


def check_time_axis(time_s: np.ndarray, make_error: Callable[[str, int], Exception], *,
                    quantum_s: np.ndarray | float | None = None) -> np.ndarray:
    """Check that a time axis increases strictly and is evenly sampled; return its uniform grid.

    The step dt and the start t0 are the least-squares fit of t = t0 + k dt
    to every sample.  The axis is even when some uniform grid passes every
    sample within max(quantum_s / 2, :data:`TIME_SPACING_TOLERANCE` dt)
    (quantum_s: the unit of the last printed digit, :func:`printed_quantum`;
    0 when None).

    Parameters
    ----------
    time_s : numpy.ndarray
        The times, in s (at least 2).
    make_error : callable
        ``make_error(problem, index)`` builds the error for the sample at ``index``.
    quantum_s : numpy.ndarray or float, optional
        The printing quantum of each time (or of all), in s.

    Returns
    -------
    numpy.ndarray
        t0 + k dt for k = 0 .. n-1, in s.

    Raises
    ------
    Exception
        Whatever ``make_error`` builds, when there are fewer than 2 samples, a
        time is not finite, the times do not increase strictly, or no uniform
        grid passes every sample within the allowance.
    """
    t = np.asarray(time_s, dtype=float)
    if t.size < 2:
        raise make_error(f"needs at least 2 samples, has {t.size}", 0)
    if not np.isfinite(t).all():
        i = int(np.argmax(~np.isfinite(t)))
        raise make_error("time must be a finite number (NaN or inf found)", i)
    steps = np.diff(t)
    if (steps <= 0).any():
        i = int(np.argmax(steps <= 0)) + 1
        raise make_error(f"time must increase strictly (previous sample: {float(t[i - 1])!r})", i)
    k = np.arange(t.size)
    centred = k - 0.5 * (t.size - 1)
    dt = float(centred @ (t - t.mean()) / (centred @ centred))
    t0 = float(t.mean() - dt * 0.5 * (t.size - 1))
    quantum = np.zeros(t.shape) if quantum_s is None else np.broadcast_to(np.asarray(quantum_s, float), t.shape)
    allowed = np.maximum(0.5 * quantum, TIME_SPACING_TOLERANCE * dt)
    residual = t - (t0 + dt * k)
    if not (np.abs(residual) <= allowed).all() and not _on_some_grid(t, allowed, dt, residual):
        i = int(np.argmax(np.abs(residual) / allowed))
        digit = f"half the last printed digit, {quantum[i]:.3g} s, or " if quantum[i] > 0 else ""
        raise make_error(f"irregular sampling: this time lies {residual[i]:+.3g} s off the uniform grid "
                         f"t0 + k dt fitted to the whole record (dt = {dt:.9g} s, {1.0 / dt:.9g} Hz); allowed: "
                         f"{allowed[i]:.3g} s ({digit}{TIME_SPACING_TOLERANCE:g} of a step, whichever is "
                         "larger); resample the record evenly", i)
    return t0 + dt * k


def _on_some_grid(t: np.ndarray, allowed: np.ndarray, dt_fit: float, residual: np.ndarray) -> bool:
    """Whether some grid a + b k passes every t_k within ``allowed`` (exact minimax test).

    For a slope b an intercept exists when gap(b) = max(t - allowed - b k) -
    min(t + allowed - b k) <= 0; gap is convex in b, and only slopes within
    (|r_last - r_first| + allowed_first + allowed_last) / (n - 1) of the fitted
    one can have gap <= 0, so a golden-section search over that bracket decides.
    """
    k = np.arange(t.size)
    low, high = t - allowed, t + allowed
    slack = 16 * np.finfo(float).eps * float(np.abs(t).max())

    def gap(b: float) -> float:
        return float(np.max(low - b * k) - np.min(high - b * k))

    half = (abs(residual[-1] - residual[0]) + allowed[0] + allowed[-1]) / (t.size - 1)
    a, b = dt_fit - half, dt_fit + half
    ratio = 0.5 * (np.sqrt(5.0) - 1.0)
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    gc, gd = gap(c), gap(d)
    for _ in range(200):
        if min(gc, gd) <= slack:
            return True
        if b - a <= 4 * np.finfo(float).eps * abs(dt_fit):
            break
        if gc < gd:
            b, d, gd = d, c, gc
            c = b - ratio * (b - a)
            gc = gap(c)
        else:
            a, c, gc = c, d, gd
            d = a + ratio * (b - a)
            gd = gap(d)
    return False
