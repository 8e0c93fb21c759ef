"""The analogues of the paper's Figures 6-19: for each of the four tests, the signals the
paper plots (docs/metrics.md section 6), the three methods on one set of axes:

1. vehicle side slip beta;
2. yaw rate r against the neutral-steer r* = vx delta / l;
3. the inner driving wheel: slip ratio (top) and longitudinal tyre force (bottom);
4. both driven (rear) wheel speeds.

Time runs from the steer onset, as in the paper's plots (the 5 s after a step, the 6 s of
a sine). A run that lost stability ends where it was lost, marked with a cross. matplotlib
(Agg) is imported inside the functions only.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from evdiff.experiments.paper import CONTROLLER_LABELS, CONTROLLERS, SCENARIO_LABELS, SCENARIOS

COLOURS = {"equal-torque": "tab:blue", "ackermann": "tab:orange", "side-slip-pid": "tab:green"}
SIGNALS = (
    ("side_slip", "vehicle side-slip angle"),
    ("yaw_rate", "yaw rate against the neutral-steer yaw rate r*"),
    ("inner_wheel", "inner driving wheel: slip ratio and longitudinal force"),
    ("wheel_speeds", "driven (rear) wheel speeds"),
)


@dataclass(frozen=True)
class FigureInfo:
    file: str
    scenario: str
    signal: str
    caption: str


def figure_count() -> int:
    return len(SCENARIOS) * len(SIGNALS)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _label(run) -> str:
    text = CONTROLLER_LABELS.get(run.controller, run.controller)
    sol = run.solution
    if not sol.stable:
        text += f" (lost at {sol.t_loss_s - sol.scenario.onset_s:.2f} s: {sol.cause})"
    return text


def _plot_lines(ax, runs, scenario, signal, **style):
    for c in CONTROLLERS:
        run = runs[(scenario, c)]
        sol = run.solution
        t = sol.t - sol.scenario.onset_s
        sel = t >= -1e-9
        y = sol[signal][sel]
        ax.plot(t[sel], y, color=COLOURS[c], label=_label(run), **style)
        if not sol.stable and sel.any():
            ax.plot(t[sel][-1], y[-1], "x", color=COLOURS[c], ms=8, mew=2)


def _finish(fig, axes, scenario, title, path):
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time after the steer onset (s)")
    fig.suptitle(f"{SCENARIO_LABELS[scenario]} at 15 m/s: {title}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def make_figures(runs: dict, folder, progress=None) -> list[FigureInfo]:
    """Draw the 16 figures of ``runs`` (``{(scenario, controller): Run}``) into ``folder``."""
    plt = _plt()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for scenario in SCENARIOS:
        window = runs[(scenario, CONTROLLERS[0])].solution.scenario.metric_window_s
        for signal, title in SIGNALS:
            name = f"{scenario}_{signal}.png"
            if signal == "inner_wheel":
                fig, axes = plt.subplots(2, 1, figsize=(7, 5.2), sharex=True)
                _plot_lines(axes[0], runs, scenario, "slip_ratio_inner")
                axes[0].set_ylabel("inner wheel slip ratio (-)")
                _plot_lines(axes[1], runs, scenario, "fx_inner_N")
                axes[1].set_ylabel("inner wheel Fx (N)")
                axes[0].legend(fontsize=7)
            else:
                fig, ax = plt.subplots(figsize=(7, 3.6))
                axes = [ax]
                if signal == "side_slip":
                    _plot_lines(ax, runs, scenario, "side_slip_rad")
                    ax.axhline(0.0, color="k", lw=0.6)
                    ax.set_ylabel("side slip beta (rad)")
                elif signal == "yaw_rate":
                    _plot_lines(ax, runs, scenario, "yaw_rate_radps")
                    ref = runs[(scenario, "side-slip-pid")].solution
                    t = ref.t - ref.scenario.onset_s
                    sel = t >= -1e-9
                    ax.plot(t[sel], ref["yaw_rate_target_radps"][sel], "k--", lw=1.0,
                            label="r* = vx delta / l (neutral steer)")
                    ax.set_ylabel("yaw rate r (rad/s)")
                else:
                    for c in CONTROLLERS:
                        run = runs[(scenario, c)]
                        sol = run.solution
                        t = sol.t - sol.scenario.onset_s
                        sel = t >= -1e-9
                        ax.plot(t[sel], sol["wheel_speed_rr_radps"][sel], color=COLOURS[c],
                                label=f"{_label(run)}: rear-right (3)")
                        ax.plot(t[sel], sol["wheel_speed_rl_radps"][sel], color=COLOURS[c], ls="--",
                                label=f"{CONTROLLER_LABELS[c]}: rear-left (4)")
                    ax.set_ylabel("wheel speed (rad/s)")
                ax.legend(fontsize=7)
            for ax in axes:
                ax.set_xlim(0.0, window)
            _finish(fig, axes, scenario, title, folder / name)
            plt.close(fig)
            out.append(FigureInfo(name, scenario, signal, f"{SCENARIO_LABELS[scenario]}: {title}"))
            if progress is not None:
                progress(f"figure {name}")
    return out
