"""Packed vectors declared as named rows with units.

The compiled kernels exchange float64 vectors (a state, a parameter block, a log row).
Each such vector is declared once as a :class:`Layout`: an ordered list of
:class:`Row` (name, unit, what it is). Everything else derives from that declaration:
the index constants the kernels use (``S_VX = STATE["vx_mps"]``), the names and units
of a solution's signals, the observations of the Gymnasium environment, and packing
from and unpacking to mappings by name. Nothing indexes a packed vector by a bare number.

Layouts compose: :meth:`Layout.join` lays blocks end to end (each at a known offset, its
names prefixed), and a layout may end in a variable-length :class:`Table` (e.g. a gain
schedule over speed), whose row count is one of the layout's rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping

import numpy as np

WHEELS = ("fl", "fr", "rr", "rl")
"""Wheel suffixes in the paper's numbering: 1 front-left, 2 front-right, 3 rear-right,
4 rear-left."""


@dataclass(frozen=True)
class Row:
    """One entry of a packed vector: its name (with the unit in it, e.g. ``vx_mps``),
    its unit as text (``"m/s"``; ``"-"`` for a ratio, ``"flag"`` for 0/1) and what it
    is. ``signal`` False marks an internal entry (a cached cosine) that a solution does
    not show."""

    name: str
    unit: str
    description: str = ""
    signal: bool = True


def per_wheel(pattern: str, unit: str, description: str = "", signal: bool = True) -> list[Row]:
    """Four rows, wheels 1..4: ``per_wheel("fx_{w}_N", "N")`` gives fx_fl_N ... fx_rl_N."""
    return [Row(pattern.format(w=w), unit, description, signal) for w in WHEELS]


@dataclass(frozen=True)
class Table:
    """A variable-length table at the end of a layout: ``n`` rows of ``columns``, stored
    column after column (all values of the first column, then the second, ...). ``count``
    names the layout row that holds ``n``."""

    count: str
    columns: tuple[Row, ...]


class Layout:
    """An ordered set of named rows: the declaration of one packed float64 vector."""

    def __init__(self, title: str, rows: Iterable[Row], table: Table | None = None,
                 blocks: Mapping[str, int] | None = None):
        self.title = title
        self.rows: tuple[Row, ...] = tuple(rows)
        self._index: dict[str, int] = {}
        for i, row in enumerate(self.rows):
            if row.name in self._index:
                raise ValueError(f"layout '{title}': row '{row.name}' declared twice")
            self._index[row.name] = i
        if table is not None and table.count not in self._index:
            raise ValueError(f"layout '{title}': table count '{table.count}' is not a row")
        self.table = table
        self._blocks = dict(blocks or {})

    # -- reading the declaration --------------------------------------------------------
    @property
    def size(self) -> int:
        """Number of rows (the fixed part, without a table)."""
        return len(self.rows)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.rows)

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self):
        return iter(self.rows)

    def __contains__(self, name: str) -> bool:
        return name in self._index

    def __getitem__(self, name: str) -> int:
        """Index of the row ``name``."""
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"layout '{self.title}' has no row '{name}' "
                           f"(rows: {', '.join(self.names)})") from None

    def row(self, name: str) -> Row:
        return self.rows[self[name]]

    def unit(self, name: str) -> str:
        return self.row(name).unit

    def wheels(self, pattern: str) -> int:
        """Index of wheel 1 of a :func:`per_wheel` group; wheel i + 1 is at that index + i
        (checked: the four rows are consecutive, in wheel order)."""
        first = self[pattern.format(w=WHEELS[0])]
        for i, w in enumerate(WHEELS):
            if self[pattern.format(w=w)] != first + i:
                raise ValueError(f"layout '{self.title}': the rows of '{pattern}' are not consecutive")
        return first

    def offset(self, block: str) -> int:
        """Where the block ``block`` of a :meth:`join` starts."""
        try:
            return self._blocks[block]
        except KeyError:
            raise KeyError(f"layout '{self.title}' has no block '{block}' (blocks: {', '.join(self._blocks)})") from None

    # -- composition --------------------------------------------------------------------
    @classmethod
    def join(cls, title: str, blocks: Iterable[tuple[str, "Layout"]], prefix: bool = True) -> "Layout":
        """Blocks end to end. Row names get the block name as a prefix (``speed.kp``)
        unless ``prefix`` is False or the block name is empty; only the last block may
        have a table."""
        rows, offsets, table = [], {}, None
        blocks = list(blocks)
        for i, (name, layout) in enumerate(blocks):
            if layout.table is not None and i != len(blocks) - 1:
                raise ValueError(f"layout '{title}': block '{name}' has a table, so it must come last")
            offsets[name] = len(rows)
            dot = f"{name}." if (prefix and name) else ""
            rows += [Row(dot + r.name, r.unit, r.description, r.signal) for r in layout.rows]
            if layout.table is not None:
                cols = tuple(Row(dot + c.name, c.unit, c.description, c.signal) for c in layout.table.columns)
                table = Table(dot + layout.table.count, cols)
        return cls(title, rows, table, offsets)

    # -- packing ------------------------------------------------------------------------
    def zeros(self) -> np.ndarray:
        return np.zeros(self.size)

    def pack(self, values: Mapping[str, float], table: np.ndarray | None = None) -> np.ndarray:
        """The vector of ``values`` (every row named exactly once), followed by ``table``
        (shape (n, columns)) if the layout has one; the count row is filled from it."""
        names = set(values)
        count = self.table.count if self.table is not None else None
        missing = [n for n in self.names if n not in names and n != count]
        unknown = sorted(names - set(self.names))
        if missing or unknown:
            parts = ([f"missing {', '.join(missing)}"] if missing else []) + \
                    ([f"unknown {', '.join(unknown)}"] if unknown else [])
            raise ValueError(f"{self.title}: {'; '.join(parts)}")
        n = 0
        if self.table is not None:
            tab = np.zeros((0, len(self.table.columns))) if table is None else np.asarray(table, dtype=np.float64)
            if tab.ndim != 2 or tab.shape[1] != len(self.table.columns):
                raise ValueError(f"{self.title}: the table needs {len(self.table.columns)} columns "
                                 f"({', '.join(c.name for c in self.table.columns)})")
            n = tab.shape[0]
        elif table is not None:
            raise ValueError(f"{self.title}: this layout has no table")
        out = np.zeros(self.size + n * (len(self.table.columns) if self.table else 0))
        for name, value in values.items():
            out[self._index[name]] = float(value)
        if self.table is not None:
            out[self._index[count]] = n
            out[self.size:] = tab.T.ravel()
        return out

    def unpack(self, array) -> dict[str, float]:
        """``{name: value}`` of the fixed rows of a packed vector."""
        return {r.name: float(array[i]) for i, r in enumerate(self.rows)}

    def table_of(self, array) -> np.ndarray:
        """The table of a packed vector, shape (n, columns)."""
        if self.table is None:
            raise ValueError(f"{self.title}: this layout has no table")
        n = int(array[self._index[self.table.count]])
        return np.asarray(array[self.size:self.size + n * len(self.table.columns)]).reshape(len(self.table.columns), n).T

    def describe(self) -> str:
        """The declaration as a Markdown table (for documentation and help texts)."""
        lines = [f"{self.title}:", "", "| index | name | unit | what |", "|---:|---|---|---|"]
        lines += [f"| {i} | `{r.name}` | {r.unit} | {r.description} |" for i, r in enumerate(self.rows)]
        if self.table is not None:
            cols = ", ".join(f"`{c.name}` ({c.unit})" for c in self.table.columns)
            lines.append(f"| {self.size}.. | table | | `{self.table.count}` rows of {cols}, column after column |")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"Layout({self.title!r}, {self.size} rows{', with a table' if self.table else ''})"
