"""Figures of one or several solutions (matplotlib is imported only here).

The figure never changes the user's matplotlib backend: it draws into the axes it is
given (``ax``), or into a new pyplot figure of whatever backend is active (a headless
machine's default is Agg). Several solutions are overlaid, one line each per signal,
labelled by what differs between them (controller, scenario, vehicle). A run that lost
stability gets a dotted vertical line at its ``t_loss_s`` on every panel.
"""

from __future__ import annotations

from pathlib import Path

from evdiff.errors import EvdiffInputError

FIGURE_FORMATS = ("png", "pdf", "svg")
"""The file formats a figure is written in (by the file's suffix)."""


def check_figure_format(fmt: str, option: str = "--figure-format") -> str:
    """``fmt`` (png, pdf or svg, any case) in lower case; anything else one input error
    naming ``option``."""
    f = str(fmt).strip().lower().lstrip(".")
    if f not in FIGURE_FORMATS:
        raise EvdiffInputError(f"{option}: a figure is written as {', '.join(FIGURE_FORMATS)}, not {str(fmt)[:20]!r}")
    return f

# Default panels: (panel id, axis label with its unit). 'motor_torques' and
# 'wheel_speeds' draw one line per motor / driven wheel of the run.
PANELS = (
    ("steer_rad", "front-wheel steer delta [rad]"),
    ("side_slip_rad", "side slip beta [rad]"),
    ("yaw_rate_radps", "yaw rate r [rad/s]"),
    ("motor_torques", "motor torque [N m]"),
    ("slip_ratio_inner", "inner driven wheel slip ratio [-]"),
    ("wheel_speeds", "driven wheel speed [rad/s]"),
)

_UNIT_SUFFIXES = {"_radps": "rad/s", "_rad": "rad", "_mps2": "m/s^2", "_mps": "m/s", "_Nm": "N m", "_N": "N",
                  "_W": "W", "_J": "J", "_s": "s", "_m": "m", "_kg": "kg", "_Pa": "Pa"}
_WHEEL_WORDS = {"fl": "front-left", "fr": "front-right", "rr": "rear-right", "rl": "rear-left",
                "front": "front axle", "rear": "rear axle"}
_WORDS = {"side_slip_rad": "side slip beta", "yaw_rate_radps": "yaw rate r", "steer_rad": "steer delta",
          "yaw_rate_target_radps": "target r* = vx delta / l", "vx_mps": "forward speed vx",
          "vy_mps": "lateral speed vy", "roll_rad": "roll angle"}


def signal_label(name: str, unit: str | None = None) -> str:
    """A readable name of a signal with its unit: 'torque_rr_Nm' -> 'torque rear-right [N m]'."""
    words = _WORDS.get(name)
    stem = name
    if words is None:
        for suffix in sorted(_UNIT_SUFFIXES, key=len, reverse=True):
            if stem.endswith(suffix):
                stem = stem[: -len(suffix)]
                unit = unit or _UNIT_SUFFIXES[suffix]
                break
        words = " ".join(_WHEEL_WORDS.get(w, w) for w in stem.split("_"))
    return f"{words} [{unit or '-'}]"


def _labels(sols, labels):
    """One legend label per solution: what differs between them (else the controller)."""
    if labels is not None:
        if len(labels) != len(sols):
            raise EvdiffInputError(f"labels: give one per solution ({len(sols)}), got {len(labels)}")
        return [str(x) for x in labels]
    fields = [("controller", lambda s: s.controller), ("scenario", lambda s: getattr(s.scenario, "name", "")),
              ("vehicle", lambda s: s.vehicle_name)]
    differ = [get for _, get in fields if len({get(s) for s in sols}) > 1] or [fields[0][1]]
    out = [", ".join(str(get(s)) for get in differ) for s in sols]
    if len(set(out)) < len(out):  # still equal (the same run twice, settings differ): number them
        out = [f"{o} #{i + 1}" for i, o in enumerate(out)]
    return out


def _panel_lines(sol, name):
    """(values, what) of each line a panel draws for one solution."""
    if name == "motor_torques":
        return [(sol[f"torque_{m}_Nm"], f"motor {_WHEEL_WORDS.get(m, m)}") for m in sol.motors]
    if name == "wheel_speeds":
        return [(sol[f"wheel_speed_{w}_radps"], _WHEEL_WORDS[w]) for w in sol.driven]
    return [(sol[name], None)]


def plot_solutions(sols, path=None, signals=None, ax=None, labels=None):
    """Stacked panels of one or several runs: by default the steer input, side slip, yaw
    rate against r* = vx delta / l, each motor's torque, the inner driven wheel's slip
    ratio and the driven wheels' speeds; or the named ``signals`` (one panel each).

    ``sols``: a Solution or a list of them (overlaid). ``ax``: a matplotlib Axes (one
    panel) or a sequence of Axes (one per panel) to draw into; default: a new figure.
    ``labels``: the legend's name of each solution. ``path``: save the figure there
    (.png, .pdf or .svg). Returns the figure."""
    sols = list(sols) if isinstance(sols, (list, tuple)) else [sols]
    if not sols:
        raise EvdiffInputError("plot: no solution given")
    if signals is not None:
        signals = [signals] if isinstance(signals, str) else list(signals)
        for s in signals:
            if s not in sols[0].names:
                raise EvdiffInputError(f"signals: no signal {s!r} (signals: {', '.join(sols[0].names)})")
        panels = [(s, signal_label(s, sols[0].unit(s))) for s in signals]
    else:
        panels = list(PANELS)
    if path is not None:
        suffix = Path(path).suffix.lstrip(".").lower()
        if suffix not in FIGURE_FORMATS:
            raise EvdiffInputError(f"{path}: a figure is written as {', '.join('.' + f for f in FIGURE_FORMATS)}, "
                                   f"not {quote_suffix(suffix)}")
    owned = ax is None
    if owned:
        import matplotlib.pyplot as plt  # the active backend, never switched

        fig, axes = plt.subplots(len(panels), 1, figsize=(7, 1.7 * len(panels) + 0.6), sharex=True, squeeze=False)
        axes = list(axes[:, 0])
    else:
        axes = list(ax.ravel()) if hasattr(ax, "ravel") else list(ax) if isinstance(ax, (list, tuple)) else [ax]
        if len(axes) != len(panels):
            raise EvdiffInputError(f"ax: give one Axes per panel ({len(panels)}: "
                                   f"{', '.join(p for p, _ in panels)}), got {len(axes)}; or name the panels "
                                   "with signals=[...]")
        fig = axes[0].figure
    names = _labels(sols, labels)
    overlay = len(sols) > 1
    for sol, who in zip(sols, names):
        colours = {}
        for a, (name, ylabel) in zip(axes, panels):
            for values, what in _panel_lines(sol, name):
                label = what if not overlay else (who if what is None else f"{who}: {what}")
                if label is None:
                    label = signal_label(name).rsplit(" [", 1)[0]
                line, = a.plot(sol.t, values, lw=1.1, label=label)
                colours.setdefault(name, line.get_color())
            if name == "yaw_rate_radps":
                a.plot(sol.t, sol["yaw_rate_target_radps"], "--", lw=0.8, color=colours[name],
                       label=("target r* = vx delta / l" if not overlay else f"{who}: r* = vx delta / l"))
            a.set_ylabel(ylabel, fontsize=8)
        if not sol.stable and sol.t_loss_s is not None:
            for i, a in enumerate(axes):  # on every panel, in the first one's legend
                a.axvline(sol.t_loss_s, ls=":", lw=1.2, color="red" if not overlay else colours[panels[0][0]],
                          label=(f"{who + ': ' if overlay else ''}lost stability ({sol.cause}), "
                                 f"t = {sol.t_loss_s:.2f} s") if i == 0 else "_t_loss")
    for a in axes:
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=6, loc="best")
    axes[-1].set_xlabel("time t [s]")
    if owned:
        title = ", ".join(dict.fromkeys(f"{s.controller} / {getattr(s.scenario, 'name', '')} / {s.vehicle_name}"
                                        for s in sols)) if not overlay else "; ".join(names)
        fig.suptitle(title, fontsize=9)
        fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
        if owned:
            import matplotlib.pyplot as plt

            plt.close(fig)
    return fig


def quote_suffix(suffix: str) -> str:
    return f"'.{suffix}'" if suffix else "a name without a suffix"


def plot_solution(sol, path=None, signals=None, ax=None):
    """:func:`plot_solutions` of one run (kept for the callers of one solution)."""
    return plot_solutions(sol, path=path, signals=signals, ax=ax)
