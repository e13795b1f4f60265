"""Preallocated time-history recorder and the run output files (CSV and JSON).

The lockstep loop appends one tuple of raw values per step. Tuples are staged in a short
list and copied into a preallocated numpy array in blocks: a per-step numpy row write
costs about 1 us in CPython, a list append about 0.06 us and a block copy a few tenths of
a microsecond per row. Columns a compiled model writes itself (the AFC signals, written
by its kernel at each step: :meth:`systems.afc.AfcStepper.advance_recorded`) live in a
second preallocated array, :attr:`Recorder.block`, row for row with the appended ones.
Unit conversion to the output columns happens once, vectorised, when the history is
written.
"""

from __future__ import annotations

import contextlib
import csv
import itertools
import json
import math
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

_BLOCK = 256


class Recorder:
    """A growing table of float rows with named columns, preallocated.

    Parameters
    ----------
    columns
        Names of the raw values in each appended row.
    capacity
        Rows to preallocate; the arrays grow (doubling) if a run goes longer.
    block_columns
        Names of the columns written directly into :attr:`block` (after ``columns``):
        row ``len(recorder)`` is the one the next :meth:`append` makes; the block always
        has room for the rows until the next flush.
    """

    def __init__(
        self, columns: Sequence[str], capacity: int, block_columns: Sequence[str] = ()
    ) -> None:
        self._appended = len(columns)
        self.columns = tuple(columns) + tuple(block_columns)
        self._rows = 0
        self._stage: list[tuple[float, ...]] = []
        self.append = self._stage.append  # the hot path: one list append per step
        # One array for all columns; the block is a view of its last ones.
        self._data: np.ndarray = np.zeros((max(capacity, _BLOCK) + _BLOCK + 1, len(self.columns)))
        self.block = self._data[:, self._appended :]

    def _allocate(self, rows: int) -> None:
        data = np.zeros((rows, len(self.columns)))
        data[: self._data.shape[0]] = self._data
        self._data = data
        self.block = data[:, self._appended :]

    def _flush(self) -> None:
        n = len(self._stage)
        if n == 0:
            return
        end = self._rows + n
        if end + _BLOCK + 1 > self._data.shape[0]:
            self._allocate(max(end + _BLOCK + 1, 2 * self._data.shape[0]))
        # fromiter over the flattened rows: a third cheaper than converting the tuples.
        flat = np.fromiter(itertools.chain.from_iterable(self._stage), float, n * self._appended)
        self._data[self._rows : end, : self._appended] = flat.reshape(n, -1)
        self._rows = end
        self._stage.clear()

    def maybe_flush(self) -> bool:
        """Copy staged rows into the array once a block has accumulated; True when it did
        (:attr:`block` may then be a view of a new, larger array)."""
        if len(self._stage) < _BLOCK:
            return False
        self._flush()
        return True

    def drop_last(self) -> None:
        """Forget the last appended row (a step interrupted half-recorded)."""
        if self._stage:
            self._stage.pop()
        elif self._rows:
            self._rows -= 1

    def array(self) -> np.ndarray:
        """All rows recorded so far (a view, shape ``(rows, columns)``)."""
        self._flush()
        return self._data[: self._rows]

    def column(self, name: str) -> np.ndarray:
        """One recorded column by name."""
        return self.array()[:, self.columns.index(name)]

    def __len__(self) -> int:
        return self._rows + len(self._stage)


OutputColumn = tuple[str, Callable[[Mapping[str, np.ndarray]], np.ndarray]]
"""An output column: its name and how to compute it from the raw columns."""


def write_history_csv(
    path: Path, columns: Sequence[OutputColumn], raw: Mapping[str, np.ndarray]
) -> None:
    """Write the history CSV: one header line of column names with units, then rows.

    Written to a temporary file and renamed, so an interrupted write never leaves a
    truncated history in place of a good one.
    """
    data = np.column_stack([fn(raw) for _, fn in columns]) if columns else np.empty((0, 0))
    header = ",".join(name for name, _ in columns)
    with replacing(path) as tmp:
        np.savetxt(tmp, data, delimiter=",", header=header, comments="", fmt="%.9g")


def _jsonable(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, np.floating | np.integer):
        return _jsonable(value.item())
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    return value


def write_json(path: Path, payload: Mapping[str, Any]) -> None:
    """Write ``payload`` as indented JSON atomically (non-finite numbers become null)."""
    text = json.dumps(_jsonable(dict(payload)), indent=2) + "\n"
    with replacing(path) as tmp:
        tmp.write_text(text)


@contextlib.contextmanager
def replacing(path: Path, tmp: Path | None = None) -> Iterator[Path]:
    """Write to a temporary file (``path.part`` by default), then rename it to ``path``.

    An interrupted or failed write removes the temporary file and leaves ``path`` as it
    was: a reader never sees half a file, and no ``.part`` file is left behind.
    """
    tmp = path.with_name(path.name + ".part") if tmp is None else tmp
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def read_history_csv(path: Path) -> dict[str, np.ndarray]:
    """Read a history CSV written by :func:`write_history_csv` into named columns."""
    with open(path, newline="") as fh:
        header = next(csv.reader(fh))
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}
