"""Measured poses of a platform at commanded actuator inputs: the data a calibration fits.

A measurement row is the six slider inputs ``s1..s6`` (mm) the platform was commanded to and
the pose of P the instrument read there, ``x, y, z`` (mm) and ``rx, ry, rz`` (degrees) as a
displacement from home in the base frame (docs/conventions.md).  Any subset of the pose
components may be measured, row by row: an interferometer reads one axis, a capacitive sensor
set reads translations only.  An unmeasured component is NaN in :class:`Measurements` and an
empty cell in the CSV file.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._atomic import atomic_write
from .._text import open_text
from ..errors import ConfigError
from ..resources import MAX_INPUT_ROWS, check_input_file

POSE_COLUMNS = ("x", "y", "z", "rx", "ry", "rz")
ACTUATOR_COLUMNS = ("s1", "s2", "s3", "s4", "s5", "s6")
#: Unit of each pose component (translations mm, rotations degrees).
POSE_UNITS = ("mm", "mm", "mm", "deg", "deg", "deg")


@dataclass(frozen=True)
class Measurements:
    """Actuator inputs and the (partly) measured poses they reached.

    Parameters
    ----------
    actuators : array_like, shape (n, 6)
        Commanded slider inputs ``s1..s6``, mm from home.  Finite.
    poses : array_like, shape (n, 6)
        Measured ``(x, y, z, rx, ry, rz)`` of P, mm and degrees, displacement from home in
        the base frame; NaN where a component was not measured in that row.
    source : str
        Where the data came from (a file path, or ``"<python>"``).

    Raises
    ------
    ConfigError
        Wrong shapes, non-finite actuators, or a row that measures nothing.
    """

    actuators: np.ndarray
    poses: np.ndarray
    source: str = "<python>"

    def __post_init__(self):
        s = np.array(self.actuators, dtype=float)
        q = np.array(self.poses, dtype=float)
        where = self.source
        if s.ndim != 2 or s.shape[1] != 6 or len(s) == 0:
            raise ConfigError(f"{where}: actuators must have shape (n, 6) with n >= 1, got shape {s.shape}")
        if q.shape != s.shape:
            raise ConfigError(f"{where}: poses must have the actuators' shape {s.shape}, got shape {q.shape}")
        bad = np.flatnonzero(~np.isfinite(s).all(axis=1))
        if bad.size:
            raise ConfigError(
                f"{where}: row {bad[0] + 1} has a NaN or infinite actuator input; every row needs "
                "all six commanded inputs s1..s6 (mm)"
            )
        if np.isinf(q).any():
            raise ConfigError(f"{where}: poses contain infinite values; use NaN (an empty cell) for 'not measured'")
        empty = np.flatnonzero(np.isnan(q).all(axis=1))
        if empty.size:
            raise ConfigError(
                f"{where}: row {empty[0] + 1} measures no pose component; drop it or fill in what was measured"
            )
        for a in (s, q):
            a.setflags(write=False)
        object.__setattr__(self, "actuators", s)
        object.__setattr__(self, "poses", q)

    def __len__(self) -> int:
        return len(self.actuators)

    @property
    def measured(self) -> np.ndarray:
        """Which components each row measured, bool, shape (n, 6)."""
        return ~np.isnan(self.poses)

    @property
    def count(self) -> int:
        """Number of measured scalar components (the equations of a fit)."""
        return int(self.measured.sum())

    @property
    def components(self) -> tuple[str, ...]:
        """Names of the components measured in at least one row, in pose order."""
        return tuple(c for c, m in zip(POSE_COLUMNS, self.measured.any(axis=0)) if m)

    def check_stroke(self, platform) -> None:
        """Raise :class:`ConfigError` for a row whose inputs leave a slider's stroke.

        Parameters
        ----------
        platform : Platform
        """
        lo, hi = platform.strokes[:, 0], platform.strokes[:, 1]
        out = (self.actuators < lo) | (self.actuators > hi)
        if out.any():
            k, leg = (int(v[0]) for v in np.nonzero(out))
            raise ConfigError(
                f"{self.source}: row {k + 1}: s{leg + 1} = {self.actuators[k, leg]:.6g} mm is beyond the stroke "
                f"[{lo[leg]:g}, {hi[leg]:g}] mm of platform {platform.name!r}; fix the row or the platform file"
            )

    def subset(self, components) -> "Measurements":
        """The same rows with only ``components`` (e.g. ``"xyz"`` or ``("x", "rz")``) kept."""
        names = _parse_components(components)
        q = np.where(np.isin(POSE_COLUMNS, names), self.poses, np.nan)
        keep = ~np.isnan(q).all(axis=1)
        return Measurements(self.actuators[keep], q[keep], source=self.source)

    def to_csv(self, path) -> None:
        """Write the file :func:`read_measurements` reads (header ``s1..s6`` + measured components).

        Numbers with 12 significant digits (1e-9 mm resolution at the stroke); unmeasured cells
        empty.
        """
        cols = [j for j, m in enumerate(self.measured.any(axis=0)) if m]
        with atomic_write(path, "w", newline="") as fh:  # whole or not at all
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(list(ACTUATOR_COLUMNS) + [POSE_COLUMNS[j] for j in cols])
            for s, q in zip(self.actuators, self.poses):
                w.writerow([f"{v:.12g}" for v in s] + ["" if math.isnan(q[j]) else f"{q[j]:.12g}" for j in cols])


def _parse_components(components) -> tuple[str, ...]:
    """``"xyzrxryrz"``, ``"x,y,rz"`` or a sequence of names → names in pose order."""
    if isinstance(components, str):
        text = components.replace(",", "").replace(" ", "")
        names, k = [], 0
        while k < len(text):
            step = 2 if text[k] == "r" else 1
            names.append(text[k : k + step])
            k += step
    else:
        names = list(components)
    unknown = [c for c in names if c not in POSE_COLUMNS]
    if unknown or not names:
        raise ConfigError(
            f"measured components must be drawn from {','.join(POSE_COLUMNS)} "
            f"(e.g. 'xyzrxryrz' or 'xyz'), got {components!r}"
        )
    return tuple(c for c in POSE_COLUMNS if c in names)


def read_measurements(path, max_rows=MAX_INPUT_ROWS) -> Measurements:
    """Read a measurements CSV file.

    The header names ``s1..s6`` (each once) and any non-empty subset of ``x,y,z,rx,ry,rz``,
    in any order; lines starting with ``#`` are comments.  Every row has one cell per header
    column; an empty pose cell means "not measured in this row".

    Parameters
    ----------
    path : str or Path
    max_rows : int or None
        Ceiling on the data rows (:data:`elastokin.resources.MAX_INPUT_ROWS`; 0 or None: none),
        checked on the file's size before it is read and on the rows.

    Returns
    -------
    Measurements

    Raises
    ------
    ConfigError
        Missing file, wrong header (missing, unknown or repeated column), a ragged row, a
        cell that is not a number, an empty or NaN actuator cell, a row that measures nothing.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"measurements file {path} does not exist")
    check_input_file(path, max_rows)
    expected = f"a header with s1,...,s6 and any of {','.join(POSE_COLUMNS)}"
    with open_text(path) as fh:
        lines = [(n, line) for n, line in enumerate(fh, start=1) if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise ConfigError(f"{path} is empty; expected {expected}")
    if max_rows and len(lines) - 1 > max_rows:
        check_input_file(path, max_rows, rows=len(lines) - 1, counted_all=True)
    rows = csv.reader(line for _, line in lines)
    header = [h.strip() for h in next(rows)]
    unknown = [h for h in header if h not in ACTUATOR_COLUMNS + POSE_COLUMNS]
    repeated = sorted({h for h in header if header.count(h) > 1})
    missing = [c for c in ACTUATOR_COLUMNS if c not in header]
    pose_cols = [c for c in POSE_COLUMNS if c in header]
    for problem, names in (("unknown", unknown), ("repeated", repeated), ("missing", missing)):
        if names:
            raise ConfigError(f"{path} line {lines[0][0]}: {problem} column(s) {', '.join(names)}; expected {expected}")
    if not pose_cols:
        raise ConfigError(f"{path} line {lines[0][0]}: no pose column; expected {expected}")
    s_idx = [header.index(c) for c in ACTUATOR_COLUMNS]
    q_idx = {POSE_COLUMNS.index(c): header.index(c) for c in pose_cols}
    actuators, poses = [], []
    for (lineno, _), row in zip(lines[1:], rows):
        if len(row) != len(header):
            raise ConfigError(
                f"{path} line {lineno}: {len(row)} cells for {len(header)} columns; every row needs "
                "one cell per header column (an empty cell for an unmeasured component)"
            )
        cells = [c.strip() for c in row]
        s = [_number(cells[k], path, lineno, header[k]) for k in s_idx]
        if any(math.isnan(v) for v in s):
            leg = next(j for j, v in enumerate(s) if math.isnan(v))
            raise ConfigError(
                f"{path} line {lineno}: actuator s{leg + 1} is empty or NaN; every row needs all six "
                "commanded inputs (mm)"
            )
        q = [math.nan] * 6
        for j, k in q_idx.items():
            q[j] = _number(cells[k], path, lineno, header[k])
        actuators.append(s)
        poses.append(q)
    if not actuators:
        raise ConfigError(f"{path} has a header but no rows")
    try:
        return Measurements(np.array(actuators), np.array(poses), source=str(path))
    except ConfigError as exc:  # name the file line, not the data row
        raise ConfigError(str(exc).replace("row ", "data row ", 1)) from None


def _number(cell, path, lineno, column) -> float:
    if cell == "":
        return math.nan
    try:
        value = float(cell)
    except ValueError:
        raise ConfigError(f"{path} line {lineno}: column {column} holds {cell!r}, not a number") from None
    if math.isinf(value):
        raise ConfigError(f"{path} line {lineno}: column {column} is infinite")
    return value
