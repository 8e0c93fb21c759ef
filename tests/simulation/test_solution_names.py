"""One naming rule: what a Solution reports is keyed by signal names that carry their
unit, and it prints as one short line."""

from __future__ import annotations


def test_final_metrics_and_repr_follow_the_signal_names(run):
    """final()'s keys are signals sol[...] takes (the old 'beta'/'yaw_rate' were not), and
    each equals that signal's last value; a stable run's t_loss_s is None in the metrics
    as on the solution (it was -1.0 there); the step counter is named for the run's method
    family, not rk4 (the default is rk2); repr is one line without the log's numbers."""
    sol = run("equal-torque", "step-0.1")
    final = sol.final()
    assert {"side_slip_rad", "yaw_rate_radps", "vx_mps", "time_s"} <= set(final) <= set(sol.names)
    assert all(final[k] == sol[k][-1] for k in final)
    assert sol.stable and sol.t_loss_s is None and sol.metrics()["t_loss_s"] is None
    assert sol.meta["method"] == "rk2" and sol.rk_steps >= len(sol) - 1 and not hasattr(sol, "rk4_steps")
    text = repr(sol)
    assert "\n" not in text and len(text) < 200, text
    assert f"{len(sol)} x {len(sol.columns)}" in text and "fsae-ev" in text and "equal-torque" in text
    assert "stable" in text and "duration 6.000 s" in text
