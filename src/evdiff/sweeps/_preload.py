"""Imported by the forkserver of :class:`~evdiff.sweeps.executors.ProcessExecutor` before
it forks any worker: loads evdiff and its compiled closed loop once, so every forked
worker starts warm. Importing it anywhere else only costs the warm-up (~1 s).

On Linux it also asks the kernel to end the forkserver when its parent (the sweep's
process) dies, ``prctl(PR_SET_PDEATHSIG, SIGKILL)``: a killed sweep leaves no forkserver.
(Forked workers do not inherit the setting; they watch their parent themselves, see
``evdiff.sweeps.executors._worker_init``.) Elsewhere the forkserver ends when its last
connection to the sweep closes, as ``multiprocessing`` does by itself."""

import signal
import sys

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def _in_forkserver() -> bool:
    """Whether this import runs inside multiprocessing's forkserver (its main loop calls it)."""
    frame = sys._getframe()
    while frame is not None:
        if frame.f_globals.get("__name__") == "multiprocessing.forkserver" and frame.f_code.co_name == "main":
            return True
        frame = frame.f_back
    return False


if sys.platform.startswith("linux") and _in_forkserver():
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - no libc prctl: the fallback above
        pass

try:  # a failure here must not break the forkserver: workers then warm up on first use
    from evdiff.sweeps.runner import warm_up

    warm_up()
except Exception:  # noqa: BLE001  # pragma: no cover
    pass
