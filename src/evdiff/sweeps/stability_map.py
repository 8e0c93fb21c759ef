"""The stability-map study: steer amplitude x speed for each controller; where each one
stays stable and how large its side-slip error e_beta (E34) is.

    from evdiff.sweeps.stability_map import stability_map
    result = stability_map("out/map", controllers=["equal-torque", "side-slip-pid"])
    result.png, result.markdown, result.results   # the figure, the summary, the rows

It is an ordinary sweep (:func:`stability_map_spec` builds its spec), so it runs on the
same executors and resumes the same way. Its runs are stored in ``out_dir/runs`` (a sweep
folder: ``pandas.read_parquet(out_dir / "runs")``), the figure and summary in ``out_dir``.
"""

from __future__ import annotations

import math

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from evdiff.sweeps.executors import DEFAULT_DASK_TIMEOUT_S
from evdiff.sweeps.spec import MAX_RUNS, SweepSpec, resolve_spec
from evdiff.sweeps.sweep import Sweep

RUNS_FOLDER = "runs"

DEFAULT_CONTROLLERS = ("equal-torque", "ackermann", "side-slip-pid")
DEFAULT_SPEEDS = (10.0, 15.0, 20.0, 25.0)
DEFAULT_AMPLITUDES = (0.04, 0.06, 0.08, 0.10, 0.12, 0.14)
AMP, SPEED = "scenario.amplitude_rad", "scenario.speed_mps"

SHORT_CAUSE = {
    "side slip beyond limit": "slip", "spin": "spin", "speed collapse": "speed", "wheel lock": "lock",
    "wheel flare": "flare", "non-finite state": "NaN", "integrator refused: too stiff": "stiff", "error": "error",
}


def stability_map_spec(vehicle: str = "fsae-ev", controllers=DEFAULT_CONTROLLERS, scenario: str = "step",
                       speeds=DEFAULT_SPEEDS, amplitudes=DEFAULT_AMPLITUDES, duration_s: float | None = None,
                       chunk_size: int | None = None) -> SweepSpec:
    """The sweep of the map: a step (or the paper's 1/6 Hz sine) steer of each amplitude at
    each speed, for each controller."""
    if scenario not in ("step", "sine"):
        raise ValueError(f"scenario must be 'step' or 'sine', got {scenario!r}")
    base = {"kind": scenario, "name": f"{scenario} steer", "amplitude_rad": float(amplitudes[0])}
    if duration_s is not None:
        base["duration_s"] = float(duration_s)
    return SweepSpec(name=f"stability-map-{scenario}", vehicle=str(vehicle), controllers=list(controllers),
                     scenario=base, grid={SPEED: [float(v) for v in speeds], AMP: [float(a) for a in amplitudes]},
                     chunk_size=chunk_size)


@dataclass
class StabilityMap:
    results: object  # pandas DataFrame, one row per run
    png: Path
    markdown: Path
    summary: object  # SweepSummary


def _cells(df, controller):
    """(speeds, amplitudes, e_beta[a, s], label[a, s], unstable[a, s]) for one controller."""
    sub = df[df["controller"] == controller]
    speeds = sorted(df[SPEED].unique())
    amps = sorted(df[AMP].unique())
    eb = np.full((len(amps), len(speeds)), np.nan)
    lab = np.full((len(amps), len(speeds)), "", dtype=object)
    bad = np.zeros((len(amps), len(speeds)), dtype=bool)
    for _, r in sub.iterrows():
        i, j = amps.index(r[AMP]), speeds.index(r[SPEED])
        err = r.get("error")
        if isinstance(err, str) and err:
            bad[i, j], lab[i, j] = True, "error"
            continue
        # e_beta is None (NaN in the table) when the run's metric window held no samples
        e_beta = r["e_beta"]
        e_beta = float(e_beta) if e_beta is not None else math.nan
        eb[i, j] = e_beta
        if not bool(r["stable"]):
            bad[i, j] = True
            lab[i, j] = SHORT_CAUSE.get(r["cause"], str(r["cause"]))
        else:
            lab[i, j] = f"{1e3 * e_beta:.1f}" if math.isfinite(e_beta) else "none"
    return speeds, amps, eb, lab, bad


def plot_stability_map(df, path, title: str | None = None) -> Path:
    """One panel per controller: speed (x) by steer amplitude (y), colour = e_beta;
    unstable cells hatched and labelled with their cause, stable ones with e_beta in
    mrad."""
    from matplotlib import colors
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    path = Path(path)
    controllers = list(dict.fromkeys(df["controller"]))
    ok = (df["stable"] == True) & df["error"].isna()  # noqa: E712 - a column, not a bool
    vals = df.loc[ok, "e_beta"].to_numpy(dtype=float)
    vals = vals[np.isfinite(vals) & (vals > 0)]
    vmin, vmax = (float(vals.min()), float(vals.max())) if len(vals) else (1e-4, 1e-1)
    if vmax <= vmin:
        vmax = vmin * 10
    norm = colors.LogNorm(vmin, vmax) if vmax / vmin > 20 else colors.Normalize(0.0, vmax)
    n = len(controllers)
    fig = Figure(figsize=(4.2 * n + 1.2, 4.4), layout="constrained")
    axes = fig.subplots(1, n, squeeze=False, sharey=True)[0]
    mesh = None
    for ax, c in zip(axes, controllers):
        speeds, amps, eb, lab, bad = _cells(df, c)
        # colour shows e_beta of the stable runs only (an unstable run's is over the part it lived)
        shown = np.where(bad, np.nan, eb)
        if isinstance(norm, colors.LogNorm):
            shown = np.where(shown > 0, shown, np.nan)
        shown = np.ma.masked_invalid(shown)
        mesh = ax.pcolormesh(np.arange(len(speeds) + 1), np.arange(len(amps) + 1), shown, norm=norm,
                             cmap="viridis", edgecolors="white", linewidth=0.8)
        ax.set_facecolor("0.88")
        for i in range(len(amps)):
            for j in range(len(speeds)):
                if bad[i, j]:
                    ax.add_patch(Rectangle((j, i), 1, 1, fill=False, hatch="///", edgecolor="red", linewidth=0))
                    ax.text(j + 0.5, i + 0.5, lab[i, j], ha="center", va="center", fontsize=8,
                            color="red", fontweight="bold",
                            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8})
                elif lab[i, j]:
                    ax.text(j + 0.5, i + 0.5, lab[i, j], ha="center", va="center", fontsize=7, color="white")
        ax.set_xticks(np.arange(len(speeds)) + 0.5, [f"{v:g}" for v in speeds])
        ax.set_yticks(np.arange(len(amps)) + 0.5, [f"{a:g}" for a in amps])
        ax.set_xlabel("speed (m/s)")
        stable = int((~bad & np.isfinite(eb)).sum())
        ax.set_title(f"{c}\n{stable}/{bad.size} stable")
    axes[0].set_ylabel("steer amplitude (rad)")
    if mesh is not None:
        fig.colorbar(mesh, ax=list(axes), label=r"$e_\beta$ of the stable runs (rad)")
    if title:
        fig.suptitle(title)
    fig.supxlabel(r"numbers: $e_\beta$ in mrad;  hatched: lost stability (its cause: slip = side slip beyond "
                  "limit, spin, lock / flare = a wheel locked / spun up, speed = speed collapse)", fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path


def summary_markdown(df, title: str = "Stability map") -> str:
    """A short markdown report: stable cells per controller, the largest stable
    amplitude at each speed, e_beta on the cells every controller survives, and each
    controller's grid (e_beta in mrad, or the cause of loss)."""
    controllers = list(dict.fromkeys(df["controller"]))
    speeds = sorted(df[SPEED].unique())
    amps = sorted(df[AMP].unique())
    cells = {c: _cells(df, c) for c in controllers}
    common = np.logical_and.reduce([~cells[c][4] & np.isfinite(cells[c][2]) for c in controllers])
    out = [f"# {title}", ""]
    head = ["controller", "stable cells"] + [f"max stable amplitude at {v:g} m/s" for v in speeds]
    head.append(f"mean e_beta on the {int(common.sum())} cells all survive (mrad)")
    out += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in controllers:
        _, _, eb, _, bad = cells[c]
        ok = ~bad & np.isfinite(eb)
        row = [c, f"{int(ok.sum())}/{ok.size}"]
        for j in range(len(speeds)):
            # largest amplitude up to which every smaller one is stable too
            k = 0
            while k < len(amps) and ok[k, j]:
                k += 1
            row.append(f"{amps[k - 1]:g} rad" if k else "none")
        row.append(f"{1e3 * np.mean(eb[common]):.2f}" if common.any() else "-")
        out.append("| " + " | ".join(row) + " |")
    for c in controllers:
        _, _, _, lab, _ = cells[c]
        out += ["", f"## {c}: e_beta (mrad) or cause of loss", "",
                "| amplitude (rad) | " + " | ".join(f"{v:g} m/s" for v in speeds) + " |",
                "|" + "---|" * (len(speeds) + 1)]
        for i in reversed(range(len(amps))):
            out.append(f"| {amps[i]:g} | " + " | ".join(lab[i, j] or "-" for j in range(len(speeds))) + " |")
    return "\n".join(out) + "\n"


def stability_map(out_dir, vehicle: str = "fsae-ev", controllers=DEFAULT_CONTROLLERS, scenario: str = "step",
                  speeds=DEFAULT_SPEEDS, amplitudes=DEFAULT_AMPLITUDES, duration_s: float | None = None,
                  executor="processes", workers: int | None = None, scheduler: str | None = None,
                  progress: bool | None = None, chunk_size: int | None = None, allow_import: bool = False,
                  max_runs: int = MAX_RUNS, timeout_s: float = DEFAULT_DASK_TIMEOUT_S,
                  figure_format: str = "png") -> StabilityMap:
    """Run the map into ``out_dir/runs`` (resumable) and write ``stability_map.png`` and
    ``stability_map.md`` in ``out_dir``. ``allow_import``, ``max_runs``: as for
    :class:`~evdiff.sweeps.sweep.Sweep`."""
    from evdiff.solution.plotting import check_figure_format

    figure_format = check_figure_format(figure_format, "figure_format")
    spec = stability_map_spec(vehicle, controllers, scenario, speeds, amplitudes, duration_s, chunk_size)
    origin = f"stability map (--speeds: grid.{SPEED}, --amplitudes: grid.{AMP})"
    sweep = Sweep(resolve_spec(spec, origin=origin, allow_import=allow_import, max_runs=max_runs))
    out = Path(out_dir)
    df = sweep.run(out / RUNS_FOLDER, executor=executor, workers=workers, scheduler=scheduler, progress=progress,
                   timeout_s=timeout_s)
    title = f"Stability map: {sweep.resolved.vehicle.name}, {scenario} steer"
    png = plot_stability_map(df, out / f"stability_map.{figure_format}", title=title)
    md = out / "stability_map.md"
    md.write_text(summary_markdown(df, title=title))
    return StabilityMap(results=df, png=png, markdown=md, summary=sweep.summary)
