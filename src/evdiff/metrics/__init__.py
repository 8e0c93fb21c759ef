"""Error metrics of a run (docs/metrics.md E34-E36), stability numbers, and the energy
ledger (docs/energy.md)."""

from evdiff.metrics.energy import contact_slip_velocity, energy_ledger
from evdiff.metrics.metrics import METRICS, Metric, compute_metrics

__all__ = ["METRICS", "Metric", "compute_metrics", "contact_slip_velocity", "energy_ledger"]
