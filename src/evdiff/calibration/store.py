"""Every evaluation of a calibration, stored as it completes: one JSON line per parameter
vector in ``DIR/evaluations.jsonl``, keyed by the spec's id and the exact (hex) values of
the vector. Re-running the same spec replays the stored ones; a line cut short by an
interrupted run is ignored (that point is simulated again)."""

from __future__ import annotations

import json
from pathlib import Path


def point_key(x) -> str:
    return ",".join(float(v).hex() for v in x)


class EvaluationStore:
    FILE = "evaluations.jsonl"

    def __init__(self, out_dir: Path, spec_id: str):
        self.path = Path(out_dir) / self.FILE
        self.spec_id = spec_id
        self.records: dict[str, dict] = {}
        self.order: list[str] = []
        if self.path.is_file():
            for line in self.path.read_text().splitlines():
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    continue
                if rec.get("spec") == spec_id and rec["key"] not in self.records:
                    self.records[rec["key"]] = rec
                    self.order.append(rec["key"])
        self._fh = None

    def get(self, x):
        return self.records.get(point_key(x))

    def add(self, x, result: dict) -> dict:
        key = point_key(x)
        rec = {"spec": self.spec_id, "key": key, "x": [float(v) for v in x], **result}
        if self._fh is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fh = self.path.open("a")
        self._fh.write(json.dumps(rec) + "\n")
        self._fh.flush()
        self.records[key] = rec
        self.order.append(key)
        return rec

    def fit_records(self) -> list[dict]:
        """The fit's evaluations, in the order they were made: every stored one but the
        identifiability probes (marked ``probe``), which sit around the optimum and can
        cost less than it without being a point the optimiser chose."""
        return [self.records[k] for k in self.order if not self.records[k].get("probe")]

    def best(self) -> dict | None:
        """The fit's evaluation of least cost (None before the first)."""
        return min(self.fit_records(), key=lambda r: r["cost"], default=None)

    def close(self):
        if self._fh is not None:
            self._fh.close()
            self._fh = None
