"""Figures: they leave the user's matplotlib backend alone, draw into given axes, overlay
several runs and mark where a run lost stability."""

from __future__ import annotations

import dataclasses

import matplotlib
import pytest

from evdiff.errors import EvdiffInputError


def test_plot_keeps_backend_and_overlays_one_line_per_solution(run):
    """A library must not switch the caller's backend (the old plot() forced Agg); an
    overlay of two runs draws one line per run in a one-line panel and one per motor and
    run in the torque panel, every axis label carries a unit, legends name signals."""
    a, b = run("equal-torque", "step-0.1"), run("side-slip-pid", "step-0.1")
    before = matplotlib.get_backend()
    matplotlib.use("svg")
    try:
        fig = a.plot(others=[b])
        assert matplotlib.get_backend() == "svg"
    finally:
        matplotlib.use(before)
    by_label = {ax.get_ylabel(): ax for ax in fig.axes}
    assert all("[" in lab and lab.endswith("]") for lab in by_label)  # a unit in every label
    beta = by_label["side slip beta [rad]"]
    assert [ln.get_label() for ln in beta.get_lines()] == ["equal-torque", "side-slip-pid"]
    torques = by_label["motor torque [N m]"].get_lines()
    assert len(torques) == len(a.motors) + len(b.motors) == 4
    assert not any(ln.get_label().endswith(("_Nm", "_rad", "_radps")) for ln in torques)  # no raw column names
    steer = by_label["front-wheel steer delta [rad]"].get_lines()[0]
    assert max(steer.get_ydata()) == pytest.approx(0.1)  # the steer input is drawn


def test_plot_marks_loss_of_stability_and_draws_into_given_axes(run, tmp_path):
    """A lost run gets a vertical line at t_loss_s on each panel (here a copy of a stable
    run marked lost at 2.5 s: what is drawn, not the physics, is under test); given axes
    are drawn into, not a new figure; one Axes for several panels is refused; formats
    png, pdf and svg are written."""
    import matplotlib.figure

    sol = dataclasses.replace(run("side-slip-pid", "step-0.1"), cause="spin", t_loss_s=2.5)
    fig = matplotlib.figure.Figure()
    axes = fig.subplots(2, 1)
    assert sol.plot(signals=["side_slip_rad", "torque_rr_Nm"], ax=axes) is fig
    for ax in axes:
        marks = [ln for ln in ax.get_lines() if list(ln.get_xdata()) == [2.5, 2.5]]
        assert len(marks) == 1
    assert axes[1].get_ylabel() == "torque rear-right [N m]"
    assert "lost stability (spin), t = 2.50 s" in [t.get_text() for t in axes[0].get_legend().get_texts()]
    with pytest.raises(EvdiffInputError, match="one Axes per panel"):
        sol.plot(ax=axes[0])
    for fmt in ("png", "pdf", "svg"):
        assert sol.plot(tmp_path / f"run.{fmt}") and (tmp_path / f"run.{fmt}").stat().st_size > 5_000
    with pytest.raises(EvdiffInputError, match=r"\.png, \.pdf, \.svg"):
        sol.plot(tmp_path / "run.jpg")
