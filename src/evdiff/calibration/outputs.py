"""What a calibration writes into its folder: ``best.yaml`` (the vehicle file with the
fitted values, each marked), ``calibration.json``, ``trace.csv`` (every evaluation),
``convergence.png`` and ``series_<i>.png`` (fitted against measured, one per series target)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import yaml

from evdiff._json import jsonable


def _fmt(v: float) -> str:
    return f"{v:.6g}" if abs(v) >= 1e-4 or v == 0 else f"{v:.6e}"


def _vehicle_source(cal) -> Path | None:
    from evdiff.parameters.vehicle import PRESET_DIR

    base = Path(cal.spec.base_dir) if cal.spec.base_dir else Path.cwd()
    for cand in (base / cal.spec.vehicle, PRESET_DIR / f"{cal.spec.vehicle}.yaml"):
        if cand.suffix in (".yaml", ".yml") and cand.is_file():
            return cand
    return None


def _find(node, key):
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            if k.value == key:
                return k, v
    return None, None


def _last_line(node) -> int:
    """0-based line of the last scalar under ``node`` (a block mapping's own end mark lies
    at the next key)."""
    while isinstance(node, (yaml.MappingNode, yaml.SequenceNode)) and node.value:
        node = node.value[-1][1] if isinstance(node, yaml.MappingNode) else node.value[-1]
    return node.end_mark.line


def vehicle_file_text(cal, fitted: dict, comments: dict) -> str:
    """The vehicle file's own text with each fitted value put in and marked ``# fitted: ...``
    (``fitted``: vehicle-file dotted path -> value; a key the file does not have is
    added under its section, a flow mapping such as ``scaling: {}`` opened into a block)."""
    src = _vehicle_source(cal)
    lines = src.read_text().splitlines()
    for path, value in fitted.items():
        parts = path.split(".")
        while True:
            root = yaml.compose("\n".join(lines) + "\n")
            node, depth, knode, flow = root, 0, None, None
            for part in parts:
                if isinstance(node, yaml.MappingNode) and node.flow_style and knode is not None:
                    flow = (knode, node)
                    break
                k, v = _find(node, part)
                if k is None:
                    break
                knode, node, depth = k, v, depth + 1
            if flow is None and isinstance(node, yaml.MappingNode) and node.flow_style and knode is not None:
                flow = (knode, node)
            if flow is None:
                break
            # open a flow mapping ("scaling: {LKY: 0.8}") into a block, keeping its comment
            fk, fnode = flow
            ln = fk.start_mark.line
            line = lines[ln]
            comment = line[fnode.end_mark.column:].strip()
            ind = fk.start_mark.column + 2
            lines[ln] = line[:fk.start_mark.column] + f"{fk.value}:" + (f"  {comment}" if comment else "")
            lines[ln + 1:ln + 1] = [" " * ind + f"{k.value}: {v.value}" for k, v in fnode.value]
            if not fnode.value:
                lines.insert(ln + 1, " " * ind + "__placeholder__: 0")
        shown = json.dumps(value) if isinstance(value, str) else _fmt(value)
        text = f"{shown}  # {comments[path]}"
        if depth == len(parts) and isinstance(node, yaml.ScalarNode):
            ln = node.start_mark.line
            line = lines[ln]
            lines[ln] = line[:node.start_mark.column] + text.replace("# fitted:", f"# fitted (was {node.value}):", 1)
            continue
        # add the missing keys at the end of the deepest section found
        rest = parts[depth:]
        indent = (knode.start_mark.column + 2) if knode is not None else 0
        at = _last_line(node) + 1
        new = [" " * (indent + 2 * i) + f"{p}:" for i, p in enumerate(rest[:-1])]
        new.append(" " * (indent + 2 * (len(rest) - 1)) + f"{rest[-1]}: {text}")
        lines[at:at] = new
    lines = [ln for ln in lines if ln.strip() != "__placeholder__: 0"]
    return "\n".join(lines) + "\n"


def _vehicle_path(name: str) -> str:
    """Vehicle-file path of a spec's parameter name (controller settings live under controllers)."""
    prefix, rest = name.split(".", 1)
    return rest if prefix == "vehicle" else f"controllers.{rest}"


def write_outputs(cal, result, records: list[dict]) -> list[Path]:
    import pandas as pd

    out = Path(result.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    target_names = ", ".join(t.name for t in cal.targets)

    # best.yaml: vehicle and controller parameters (scenario parameters are not the car's)
    fitted, comments = {}, {}
    for (name, value), (lo, hi) in zip(result.parameters.items(), cal.bounds):
        if name.startswith("scenario."):
            continue
        p = _vehicle_path(name)
        ident = result.identifiability["parameters"][name]
        fitted[p] = value
        comments[p] = (f"fitted: targets {target_names}, bounds [{_fmt(lo)}, {_fmt(hi)}]"
                       f"{'' if ident['identified'] else ', NOT identified by the targets'}")
    src = _vehicle_source(cal)
    tyre = Path(cal.vehicle.tyre.file)
    if src is not None and not tyre.is_absolute() and (src.parent / tyre).is_file():
        # a tyre file beside the user's vehicle file: named absolutely, so best.yaml loads from DIR
        fitted["tyre.file"] = str((src.parent / tyre).resolve())
        comments["tyre.file"] = f"{tyre} of {src.name}, as an absolute path"
    text = vehicle_file_text(cal, fitted, comments)
    header = (f"# {cal.spec.name}: {cal.spec.vehicle} with the values evdiff calibrate fitted (cost "
              f"{_fmt(result.cost)} after {result.evaluations} evaluations); lines marked 'fitted' changed\n")
    path = out / "best.yaml"
    path.write_text(header + text.replace("\nbase_dir:", "\n# base_dir:"))
    files.append(path)

    # calibration.json
    targets = []
    for t, part, c in zip(cal.targets, result.best["targets"], result.best["target_costs"]):
        entry = {"name": t.name, "controller": t.target.run.controller, "cost": c, "stable": part["stable"],
                 "cause": part["cause"], "error": part["error"]}
        if t.times is not None:
            entry["series"] = t.target.series
            entry["rms_error"] = _series_rms(t, part)
        if t.metrics:
            entry["metrics"] = {k: {"target": v if isinstance(v, bool) else
                                    {"value": v[0], "factor": v[1]} if len(v) == 3 else {"value": v[0], "tolerance": v[1]},
                                    "fitted": part["metrics"].get(k)} for k, v in t.metrics.items()}
        targets.append(entry)
    orders = [{"metric": o["metric"], "targets": [cal.targets[i].name for i in o["targets"]], "ratio": o["ratio"],
               "fitted": [result.best["targets"][i]["metrics"].get(o["metric"]) for i in o["targets"]], "cost": c}
              for o, c in zip(cal.orders, result.best.get("order_costs", []))]
    summary = {"parameters": result.parameters, "cost": result.cost, "evaluations": result.evaluations,
               "simulated_now": result.simulated, "targets": targets, **({"orders": orders} if orders else {}),
               "bounds": dict(zip(cal.names, map(list, cal.bounds))),
               "identifiability": result.identifiability, "optimizer": cal.spec.optimizer.model_dump(),
               "message": result.message}
    path = out / "calibration.json"
    path.write_text(json.dumps(jsonable(summary), indent=2) + "\n")
    files.append(path)

    # trace.csv
    rows = []
    best = math.inf
    for i, r in enumerate(records):
        if not r.get("probe"):  # an identifiability probe is not the optimiser's, never its best
            best = min(best, r["cost"])
        row = {"evaluation": i, **dict(zip(cal.names, r["x"])), "cost": r["cost"], "best_cost": best}
        row.update({f"cost_target_{j}": c for j, c in enumerate(r["target_costs"])})
        row.update({f"cost_order_{j}": c for j, c in enumerate(r.get("order_costs", []))})
        rows.append(row)
    path = out / "trace.csv"
    pd.DataFrame(rows).to_csv(path, index=False)
    files.append(path)

    files += _figures(cal, result, rows, out)
    return files


def _split(t, part):
    """The fitted series of a series target, from its residuals: yhat = y + r sqrt(N) / w."""
    res = np.asarray(part["residuals"], float)
    out, i = {}, 0
    for name, w in t.weights.items():
        y = t.measured[name]
        out[name] = y + res[i:i + len(y)] * math.sqrt(len(y)) / w
        i += len(y)
    return out


def _series_rms(t, part) -> dict:
    if part["error"]:
        return {}
    fit = _split(t, part)
    return {k: float(np.sqrt(np.mean((fit[k] - t.measured[k]) ** 2))) for k in fit}


def _figures(cal, result, rows, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ev = [r["evaluation"] for r in rows]
    ax.semilogy(ev, [max(r["cost"], 1e-300) for r in rows], ".", ms=2, alpha=0.4, label="evaluation")
    ax.semilogy(ev, [max(r["best_cost"], 1e-300) for r in rows], "k-", lw=1.2, label="best so far")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("cost")
    ax.set_title(f"{cal.spec.name}: convergence", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = out / "convergence.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    files.append(path)
    for t, part in zip(cal.targets, result.best["targets"]):
        if t.times is None or part["error"]:
            continue
        fit = _split(t, part)
        fig, axes = plt.subplots(len(fit), 1, figsize=(6, 2.2 * len(fit)), sharex=True, squeeze=False)
        for ax, (name, yhat) in zip(axes[:, 0], fit.items()):
            ax.plot(t.times, t.measured[name], "k.", ms=3, label="target")
            ax.plot(t.times, yhat, "C1-", lw=1.2, label="fitted")
            ax.set_ylabel(name, fontsize=8)
            ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize=7)
        axes[0, 0].set_title(f"target {t.name}", fontsize=9)
        axes[-1, 0].set_xlabel("time [s]")
        fig.tight_layout()
        path = out / f"series_{t.index}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    return files
