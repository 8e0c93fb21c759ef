"""Error metrics of a run (PAPER.md E34-E36) and stability numbers."""

from evdiff.metrics.metrics import compute_metrics

__all__ = ["compute_metrics"]
