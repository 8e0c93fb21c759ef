"""The results of a sweep: a Parquet dataset, one part file per finished chunk.

Layout of ``DIR``::

    DIR/part-000000-<token>.parquet   one row per run, appended as chunks finish
    DIR/part-000001-<token>.parquet
    DIR/_spec.json                    the last spec run into DIR (for reference)
    DIR/_lock                         held by the sweep writing into DIR (see below)

Every file that is not a part file starts with '_' or '.', the names Parquet readers
(pyarrow's dataset discovery) skip, so ``pandas.read_parquet(DIR)`` reads the results.

Each part file is written to a hidden temporary name in ``DIR`` (``.tmp-*``; Parquet
readers skip names starting with '.' or '_'), flushed to disk and renamed over its final
name with :func:`os.replace`, which is atomic: a reader, or a sweep killed at any moment,
sees either the whole chunk or nothing of it. Resuming reads the ``run_id`` column of the
part files and skips those runs.

One sweep at a time may write into a ``DIR``: :meth:`ResultStore.lock` takes an
exclusive ``flock`` on ``DIR/_lock`` (the operating system drops it when the process
ends, however it ends, so a killed sweep never leaves a stale lock); a second sweep into
the same ``DIR`` is refused with :class:`StoreLockedError`. (Where ``fcntl`` does not
exist, Windows, there is no lock.)

Read the results with :func:`load_results` (or ``pandas.read_parquet(DIR)``).
"""

from __future__ import annotations

import json
import os
import secrets
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from evdiff.errors import EvdiffInputError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no lock
    fcntl = None

LOCK_NAME = "_lock"
SPEC_NAME = "_spec.json"


class StoreLockedError(EvdiffInputError):
    """Another sweep is writing into the same results folder: names the folder and the lock."""

_PA_TYPES = {"float": pa.float64(), "bool": pa.bool_(), "string": pa.string(), "int": pa.int64()}
PART_GLOB = "part-*.parquet"


def _infer(value) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "float"
    return "string"


def _coerce(value, kind: str):
    if value is None:
        return None
    if kind == "float":
        return float(value) if isinstance(value, (int, float)) else None
    if kind == "int":
        return int(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None
    if kind == "bool":
        return bool(value) if isinstance(value, (bool, int)) else None
    return value if isinstance(value, str) else json.dumps(value, default=repr)


class ResultStore:
    """Append-only Parquet dataset in ``directory`` with a fixed column schema.

    ``columns`` maps column name -> 'float' | 'bool' | 'string' | 'int', in order; a row
    may carry extra keys, which are added with an inferred type. ``durable`` also
    fsyncs every part file before its rename, which protects against an operating-system
    crash or power cut (not needed against a killed or interrupted sweep: the rename is
    atomic either way); it costs ~8 ms of CPU per chunk here, so it is off by default.
    """

    def __init__(self, directory: str | Path, columns: dict[str, str] | None = None, durable: bool = False):
        self.dir = Path(directory)
        self.columns = dict(columns or {})
        self.durable = durable
        self.quarantined: list[Path] = []
        self.dir.mkdir(parents=True, exist_ok=True)
        if not self.dir.is_dir():
            raise NotADirectoryError(self.dir)
        self._next = self._count_parts()
        self._lock_fh = None

    def lock(self) -> None:
        """Take the folder's lock, or raise :class:`StoreLockedError` (never waits)."""
        if fcntl is None or self._lock_fh is not None:
            return
        path = self.dir / LOCK_NAME
        fh = open(path, "a+")
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.seek(0)
            holder = fh.read().strip() or "another process"
            fh.close()
            raise StoreLockedError(f"{self.dir}: another sweep is writing into this folder (lock {path} held by "
                                   f"{holder}); wait for it to finish or use another --out") from None
        fh.seek(0)
        fh.truncate()
        fh.write(f"pid {os.getpid()}")
        fh.flush()
        self._lock_fh = fh

    def unlock(self) -> None:
        if self._lock_fh is not None:
            self._lock_fh.close()  # closing the file drops the flock
            self._lock_fh = None

    def part_files(self) -> list[Path]:
        return sorted(self.dir.glob(PART_GLOB))

    def _count_parts(self) -> int:
        n = -1
        for p in self.part_files():
            try:
                n = max(n, int(p.name.split("-")[1]))
            except (IndexError, ValueError):
                continue
        return n + 1

    def clean_temporaries(self) -> int:
        """Remove the temporary files of writes that never finished (a killed sweep)."""
        n = 0
        for p in self.dir.glob(".tmp-*"):
            try:
                p.unlink()
                n += 1
            except OSError:
                pass
        return n

    def migrate_legacy_spec(self) -> None:
        """Rename the ``spec.json`` of a folder written before the spec became
        ``_spec.json`` (it kept ``pandas.read_parquet(DIR)`` from reading the folder);
        only a file that is a sweep's spec record (it holds a ``context_id``) is renamed."""
        old = self.dir / "spec.json"
        if old.is_file() and not (self.dir / SPEC_NAME).exists() and self.part_files():
            try:
                record = json.loads(old.read_text())
            except (OSError, ValueError, UnicodeDecodeError):
                return
            if isinstance(record, dict) and "context_id" in record:
                os.replace(old, self.dir / SPEC_NAME)

    def done_ids(self) -> set[str]:
        """Run ids already stored. A part file that cannot be read (only an operating-
        system crash or power cut between its write and the disk can leave one, see
        ``durable``) is renamed to ``_corrupt-<name>`` (readers skip it), listed in
        :attr:`quarantined`, and its runs count as not done."""
        ids: set[str] = set()
        for p in self.part_files():
            try:
                t = pq.read_table(p, columns=["run_id"])
            except (pa.ArrowInvalid, OSError, KeyError):
                bad = p.with_name(f"_corrupt-{p.name}")
                os.replace(p, bad)
                self.quarantined.append(bad)
                continue
            ids.update(t.column("run_id").to_pylist())
        return ids

    def schema_for(self, rows: list[dict]) -> pa.Schema:
        cols = dict(self.columns)
        for r in rows:
            for k, v in r.items():
                if k not in cols and v is not None:
                    cols[k] = _infer(v)
        for r in rows:  # keys that are None everywhere and unknown: keep as string
            for k in r:
                cols.setdefault(k, "string")
        return pa.schema([(k, _PA_TYPES[t]) for k, t in cols.items()])

    def append(self, rows: list[dict]) -> Path | None:
        """Write ``rows`` as one new part file, atomically. Returns its path."""
        if not rows:
            return None
        schema = self.schema_for(rows)
        kinds = {f.name: next(k for k, t in _PA_TYPES.items() if t == f.type) for f in schema}
        data = {name: [_coerce(r.get(name), kind) for r in rows] for name, kind in kinds.items()}
        table = pa.Table.from_pydict(data, schema=schema)
        token = secrets.token_hex(4)
        final = self.dir / f"part-{self._next:06d}-{token}.parquet"
        tmp = self.dir / f".tmp-{self._next:06d}-{token}.parquet"
        self._next += 1
        try:
            with open(tmp, "wb") as fh:
                pq.write_table(table, fh)
                if self.durable:
                    fh.flush()
                    os.fsync(fh.fileno())
            os.replace(tmp, final)
        except BaseException:
            try:
                tmp.unlink()
            except OSError:
                pass
            raise
        return final

    def write_json(self, name: str, obj) -> None:
        tmp = self.dir / f".tmp-{name}"
        tmp.write_text(json.dumps(obj, indent=2, default=repr))
        os.replace(tmp, self.dir / name)


def load_results(directory: str | Path, columns: list[str] | None = None):
    """All rows stored in a results directory as a pandas DataFrame, sorted by
    ``run_index`` (empty DataFrame if there are none)."""
    import pandas as pd

    d = Path(directory)
    if not d.is_dir():
        raise FileNotFoundError(f"{directory}: no such results directory")
    files = sorted(d.glob(PART_GLOB))
    if not files:
        return pd.DataFrame()
    tables = [pq.read_table(f, columns=columns) for f in files]
    table = pa.concat_tables(tables, promote_options="permissive")
    df = table.to_pandas()
    if "run_index" in df.columns:
        df = df.sort_values("run_index", kind="stable").reset_index(drop=True)
    return df
