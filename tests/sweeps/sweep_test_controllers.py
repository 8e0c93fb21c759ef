"""Controllers that sweep tests name as ``sweep_test_controllers:Class`` (this folder is on
``sys.path`` in the tests, as pytest puts it there, and handed to subprocesses)."""

from __future__ import annotations

import os
import signal

from evdiff.controllers.equal_torque import EqualTorque


class KillsItsWorker(EqualTorque):
    """The open differential, or with ``kill=True`` a crash of the process it is built in
    (SIGKILL, as a segfault or the out-of-memory killer would end it)."""

    def __init__(self, kill: bool = False, **settings):
        if kill:
            os.kill(os.getpid(), signal.SIGKILL)
        super().__init__(**settings)


not_a_controller = print
