"""Imported by the forkserver of :class:`~evdiff.sweeps.executors.ProcessExecutor` before
it forks any worker: loads evdiff and its compiled closed loop once, so every forked
worker starts warm. Importing it anywhere else only costs the warm-up (~1 s)."""

try:  # a failure here must not break the forkserver: workers then warm up on first use
    from evdiff.sweeps.runner import warm_up

    warm_up()
except Exception:  # noqa: BLE001  # pragma: no cover
    pass
