"""Error metrics of a run (docs/metrics.md E34-E36) and stability numbers."""

from evdiff.metrics.metrics import METRICS, Metric, compute_metrics

__all__ = ["METRICS", "Metric", "compute_metrics"]
