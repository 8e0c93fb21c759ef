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
    """A variable-length table after the fixed rows of a layout: ``n`` rows of ``columns``,
    stored column after column (all values of the first column, then the second, ...).
    ``count`` names the layout row that holds ``n``; with several tables, ``offset`` names
    the row that holds where this one starts (the first starts at the layout's size)."""

    count: str
    columns: tuple[Row, ...]
    offset: str | None = None


class Layout:
    """An ordered set of named rows: the declaration of one packed float64 vector."""

    def __init__(self, title: str, rows: Iterable[Row], table: Table | tuple[Table, ...] | None = None,
                 blocks: Mapping[str, int] | None = None):
        self.title = title
        self.rows: tuple[Row, ...] = tuple(rows)
        self._names = tuple(r.name for r in self.rows)
        self._index: dict[str, int] = {}
        for i, row in enumerate(self.rows):
            if row.name in self._index:
                raise ValueError(f"layout '{title}': row '{row.name}' declared twice")
            self._index[row.name] = i
        self.tables: tuple[Table, ...] = () if table is None else (table if isinstance(table, tuple) else (table,))
        for tab in self.tables:
            if tab.count not in self._index:
                raise ValueError(f"layout '{title}': table count '{tab.count}' is not a row")
            if len(self.tables) > 1 and (tab.offset is None or tab.offset not in self._index):
                raise ValueError(f"layout '{title}': with several tables each needs an offset row")
        self.table = self.tables[0] if len(self.tables) == 1 else None
        self._blocks = dict(blocks or {})

    # -- reading the declaration --------------------------------------------------------
    @property
    def size(self) -> int:
        """Number of rows (the fixed part, without a table)."""
        return len(self.rows)

    @property
    def names(self) -> tuple[str, ...]:
        return self._names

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

    def pack(self, values: Mapping[str, float], table=None) -> np.ndarray:
        """The vector of ``values`` (every row named exactly once, but the tables' count and
        offset rows, which are filled here), followed by the tables: ``table`` an array of
        shape (n, columns) for a layout with one, a mapping {count row: array} for several
        (a table not given is empty)."""
        given = table if isinstance(table, Mapping) else ({} if table is None else
                                                          {self.tables[0].count if self.tables else "": table})
        filled = {n for t in self.tables for n in (t.count, t.offset) if n is not None}
        if len(values) + len(filled) != len(self._names) or any(n not in self._index for n in values):
            missing = [n for n in self._names if n not in values and n not in filled]
            unknown = sorted(set(values) - set(self._names))
        else:
            missing = unknown = None
        if missing or unknown:
            parts = ([f"missing {', '.join(missing)}"] if missing else []) + \
                    ([f"unknown {', '.join(unknown)}"] if unknown else [])
            raise ValueError(f"{self.title}: {'; '.join(parts)}")
        extra = sorted(set(given) - {t.count for t in self.tables})
        if extra:
            raise ValueError(f"{self.title}: no table '{extra[0]}' in this layout")
        blocks = []
        for tab in self.tables:
            arr = given.get(tab.count)
            arr = np.zeros((0, len(tab.columns))) if arr is None else np.asarray(arr, dtype=np.float64)
            if arr.ndim != 2 or arr.shape[1] != len(tab.columns):
                raise ValueError(f"{self.title}: the table '{tab.count}' needs {len(tab.columns)} columns "
                                 f"({', '.join(c.name for c in tab.columns)})")
            blocks.append(arr)
        out = np.zeros(self.size + sum(b.size for b in blocks))
        for name, value in values.items():
            out[self._index[name]] = float(value)
        at = self.size
        for tab, arr in zip(self.tables, blocks):
            out[self._index[tab.count]] = arr.shape[0]
            if tab.offset is not None:
                out[self._index[tab.offset]] = at
            out[at:at + arr.size] = arr.T.ravel()
            at += arr.size
        return out

    def unpack(self, array) -> dict[str, float]:
        """``{name: value}`` of the fixed rows of a packed vector."""
        return {r.name: float(array[i]) for i, r in enumerate(self.rows)}

    def table_of(self, array, count: str | None = None) -> np.ndarray:
        """A table of a packed vector (the one named by its ``count`` row if there are
        several), shape (n, columns)."""
        tabs = [t for t in self.tables if count is None or t.count == count]
        if len(tabs) != 1:
            raise ValueError(f"{self.title}: say which table ({', '.join(t.count for t in self.tables)})"
                             if tabs else f"{self.title}: no such table")
        tab = tabs[0]
        n = int(array[self._index[tab.count]])
        at = int(array[self._index[tab.offset]]) if tab.offset is not None else self.size
        k = len(tab.columns)
        return np.asarray(array[at:at + n * k]).reshape(k, n).T

    def describe(self) -> str:
        """The declaration as a Markdown table (for documentation and help texts)."""
        lines = [f"{self.title}:", "", "| index | name | unit | what |", "|---:|---|---|---|"]
        lines += [f"| {i} | `{r.name}` | {r.unit} | {r.description} |" for i, r in enumerate(self.rows)]
        for tab in self.tables:
            cols = ", ".join(f"`{c.name}` ({c.unit})" for c in tab.columns)
            lines.append(f"| {self.size}.. | table | | `{tab.count}` rows of {cols}, column after column |")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"Layout({self.title!r}, {self.size} rows{f', {len(self.tables)} tables' if self.tables else ''})"
