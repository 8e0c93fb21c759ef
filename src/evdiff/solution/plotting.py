"""Figures of one or several solutions (matplotlib is imported only here)."""

from __future__ import annotations

from pathlib import Path

PANELS = (
    ("side_slip_rad", "side slip beta [rad]"),
    ("yaw_rate_radps", "yaw rate r [rad/s]"),
    ("slip_ratio_inner", "inner driving wheel slip ratio [-]"),
    ("fx_inner_N", "inner driving wheel Fx [N]"),
    ("wheel_speeds", "driven wheel speeds [rad/s]"),
)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_solution(sol, path=None, signals=None):
    """Five stacked panels of one run (or the named ``signals``); saves to ``path``."""
    plt = _plt()
    panels = PANELS if signals is None else [(s, f"{s} [{sol.unit(s)}]") for s in signals]
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.0 * len(panels)), sharex=True)
    axes = [axes] if len(panels) == 1 else axes
    t = sol.t
    for ax, (name, label) in zip(axes, panels):
        if name == "wheel_speeds":
            ax.plot(t, sol["wheel_speed_rl_radps"], label="rear-left (4)")
            ax.plot(t, sol["wheel_speed_rr_radps"], label="rear-right (3)")
            ax.legend(fontsize=7)
        else:
            ax.plot(t, sol[name], label=name)
            if name == "yaw_rate_radps":
                ax.plot(t, sol["yaw_rate_target_radps"], "k--", lw=0.8, label="r* = vx delta / l")
                ax.legend(fontsize=7)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    title = f"{sol.controller}, {getattr(sol.scenario, 'name', '')}"
    if not sol.stable:
        title += f" - lost stability at {sol.t_loss_s:.2f} s ({sol.cause})"
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig
