"""REPORT.md of ``evdiff reproduce``, for one car or several side by side: results first (the
paper's Table 2 beside each car's with the ratio; each claim of docs/metrics.md section 6 with
its verdict on each car and on the paper's own table, and the numbers that decide it; what
each car can reach at all), then the sensitivity table, a physics explanation written from
the runs' own numbers, the figures, the paper's controller on estimated side slip, and last
the parameters, each with its origin against the shipped preset.

Nothing in the report is typed in by hand: every number comes from the runs, the vehicle,
the paper's shipped table or the criteria of :mod:`evdiff.experiments.claims`; every verdict
from those criteria. No path of the machine appears (a preset by name, a file by its name),
and no paragraph twice (:func:`unique_paragraphs`).
"""

from __future__ import annotations

import re
from pathlib import Path

from evdiff.experiments import claims as C
from evdiff.experiments import sensitivity as S
from evdiff.experiments import window as W
from evdiff.experiments.paper import CONTROLLER_LABELS, CONTROLLERS, PROPOSED, SCENARIO_LABELS, SCENARIOS
from evdiff.models.linear import LinearModel
from evdiff.models.vehicle import G, motor_torque_limits, static_loads

YAW_CLAIMS = ("step0.1-neutral", "step0.12-pid-closest", "sine0.1-yaw", "sine0.13-pid-best", "sine0.13-et-between",
              "table2-yaw")
"""Claims that turn on how close the yaw rate at zero side slip lies to r*."""
CHECK, CROSS = "✓", "✗"


# ------------------------------------------------------------------------- parameters
def _inline_comment(rest: str) -> str | None:
    """The ``# comment`` of the value part of a YAML line (quotes respected)."""
    quote = None
    for i, ch in enumerate(rest):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or rest[i - 1].isspace()):
            return rest[i + 1:].strip()
    return None


def yaml_comments(path) -> dict[str, str]:
    """``{dotted key: inline comment}`` of a block-style YAML file (the reasons a vehicle
    file gives beside its values)."""
    out: dict[str, str] = {}
    stack: list[tuple[int, str]] = []
    try:
        text = Path(path).read_text()
    except OSError:
        return out
    for line in text.splitlines():
        m = re.match(r"^(\s*)([A-Za-z_][\w\-]*)\s*:(.*)$", line)
        if not m or line.lstrip().startswith("#"):
            continue
        indent, key, rest = len(m.group(1)), m.group(2), m.group(3)
        while stack and stack[-1][0] >= indent:
            stack.pop()
        dotted = ".".join([k for _, k in stack] + [key])
        comment = _inline_comment(rest)
        if comment:
            out[dotted] = comment
        if not rest.strip() or rest.strip().startswith("#"):
            stack.append((indent, key))
    return out


def _flatten(data: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in data.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v:  # an empty mapping (tyre.scaling: {}) is a value to list
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def vehicle_origin(vehicle, vehicle_path) -> str:
    """Where a car came from, without a path of the machine: a shipped preset by its name,
    a user's file by its file name."""
    from evdiff.parameters.vehicle import PRESET_DIR

    if vehicle_path is None:
        return "a Vehicle object built in Python"
    p = Path(vehicle_path)
    if p.resolve().parent == PRESET_DIR.resolve():
        return f"the shipped preset `{p.stem}`"
    return f"the file `{p.name}`"


def reference_preset(vehicle, vehicle_path) -> str:
    """The shipped preset a car is compared with: its own file if it is one, else the
    preset of the car's name, else the paper's car (:data:`PAPER_CARS` [0])."""
    from evdiff.experiments.paper import PAPER_CARS
    from evdiff.parameters.vehicle import PRESET_DIR

    if vehicle_path is not None and Path(vehicle_path).resolve().parent == PRESET_DIR.resolve():
        return Path(vehicle_path).stem
    if (PRESET_DIR / f"{vehicle.name}.yaml").is_file():
        return vehicle.name
    return PAPER_CARS[0]


def parameter_origins(vehicle, vehicle_path) -> dict[str, tuple[object, str, str, str]]:
    """``{dotted key: (value, origin, reason, file note)}`` of a car. The origin compares the value with
    the shipped preset (:func:`reference_preset`): "changed from preset `p` (its value)",
    else what the preset's file says of it: "paper (Table 1)", "fitted" (by evdiff calibrate)
    or "chosen" (with the preset's reason), or "not stated in the preset". The reason is the preset's; the file note is the
    car's own file's comment where that says something else."""
    from evdiff.parameters.vehicle import PRESET_DIR, load_vehicle

    name = reference_preset(vehicle, vehicle_path)
    preset_file = PRESET_DIR / f"{name}.yaml"
    preset = _flatten(load_vehicle(name).model_dump(exclude={"base_dir"}))
    preset_comments = yaml_comments(preset_file)
    own = (yaml_comments(vehicle_path) if vehicle_path is not None
           and Path(vehicle_path).resolve() != preset_file.resolve() else {})
    out = {}
    for key, value in _flatten(vehicle.model_dump(exclude={"base_dir"})).items():
        if key in ("name", "source"):
            continue
        comment = preset_comments.get(key, "")
        if key in preset and preset[key] != value:
            origin = f"changed from preset `{name}` ({preset[key]})"
        elif key not in preset:
            origin = f"not in preset `{name}`"
        elif comment.startswith("Table 1"):
            origin = "paper (Table 1)"
        elif comment.startswith("fitted"):  # a value evdiff calibrate fitted (fsae-ev-paper)
            origin = "fitted"
        elif comment:
            origin = "chosen"
        else:
            origin = "not stated in the preset"
        file_note = own[key] if own.get(key) and own[key] != comment else ""
        out[key] = (value, origin, comment, file_note)
    return out


def parameters_section(cars, number: int) -> list[str]:
    """The parameters of every car, one value and origin column each."""
    per_car = [parameter_origins(r.vehicle, r.vehicle_path) for r in cars]
    keys = list(dict.fromkeys(k for o in per_car for k in o))
    lines = [f"## {number}. Parameters used", ""]
    for r, o in zip(cars, per_car):
        n_paper = sum(1 for _, origin, _, _ in o.values() if origin == "paper (Table 1)")
        n_changed = sum(1 for _, origin, _, _ in o.values() if origin.startswith("changed"))
        lines.append(f"- `{r.label}`: {vehicle_origin(r.vehicle, r.vehicle_path)} (dump: `{r.folder}/vehicle-used.yaml`), "
                     f"compared with the preset `{reference_preset(r.vehicle, r.vehicle_path)}`: {n_paper} values are "
                     f"the paper's Table 1, {n_changed} changed from the preset. Source: {_cell(r.vehicle.source)}.")
    lines += ["", "The other values are chosen, with the reason the preset gives beside each (the paper does not "
              "give them), or fitted to the paper's results (the preset's comment says to what, within which bounds).",
              "",
              "| parameter | " + " | ".join(f"`{r.label}` | origin" for r in cars) + " | reason given |",
              "|---|" + "---|---|" * len(cars) + "---|"]
    for key in keys:
        entries = [o.get(key, (None, "-", "", "")) for o in per_car]
        if all(v is None and not reason for v, _, reason, _ in entries):
            continue  # an optional part no car has (a motor slot, a differential)
        reasons = list(dict.fromkeys(reason for _, _, reason, _ in entries if reason))
        reasons += [f"`{r.label}`'s file: {note}" for r, (_, _, _, note) in zip(cars, entries) if note]
        cells = " | ".join(f"{_cell(v)} | {_cell(origin)}" for v, origin, _, _ in entries)
        lines.append(f"| `{key}` | {cells} | {_cell(' / '.join(reasons)) or '-'} |")
    lines.append("")
    return lines


# ------------------------------------------------------------------------------ claims
PAPER_COLUMN = "paper's Table 2"


def _paper_verdict(result) -> str:
    if result is None:
        return "does not suffice"
    return "supports" if result.holds else "does not support"


def claims_table(cars, paper_claims) -> list[str]:
    """Each claim: the paper's statement, the criterion, whether the paper's own Table 2
    supports it, and its verdict on each car; then the numbers that decide each."""
    lines = ["| claim | test | the paper says | criterion | " + PAPER_COLUMN + " | "
             + " | ".join(f"`{r.label}`" for r in cars) + " |",
             "|---|---|---|---|---|" + "---|" * len(cars)]
    for i, c in enumerate(cars[0].claims):
        lines.append(f"| {c.id} | {_cell(c.scenario)} | {_cell(c.paper)} | {_cell(c.criterion)} | "
                     f"{_paper_verdict(paper_claims.get(c.id))} | "
                     + " | ".join(f"**{r.claims[i].verdict}**" for r in cars) + " |")
    lines += ["", "The numbers that decide each claim:", "",
              "| numbers of | " + PAPER_COLUMN + " | " + " | ".join(f"`{r.label}`" for r in cars) + " |",
              "|---|---|" + "---|" * len(cars)]
    for i, c in enumerate(cars[0].claims):
        paper = paper_claims.get(c.id)
        lines.append(f"| {c.id} | {_cell(paper.numbers_text()) if paper is not None else '-'} | "
                     + " | ".join(_cell(r.claims[i].numbers_text()) for r in cars) + " |")
    return lines


def table2_side_by_side(cars) -> str:
    """Markdown of Table 2 with the paper's value and, for each car, evdiff's value and
    the ratio evdiff / paper (x), all four tests; '-' where the paper gives no number."""
    from evdiff.experiments.published import paper_table2

    paper = {(r.scenario, r.controller): r for r in paper_table2().itertuples(index=False)}
    cols = ["test", "method"]
    for m, unit in (("e_beta", "rad"), ("e_r", "rad/s")):
        cols += [f"{m} paper ({unit})"] + [f"{m} `{r.label}` (x paper)" for r in cars]
    cols += [f"stable `{r.label}`" for r in cars]
    lines = ["| " + " | ".join(cols) + " |", "|---|---|" + "---:|" * (2 + 2 * len(cars)) + ":---:|" * len(cars)]
    for sc in SCENARIOS:
        for ctrl in CONTROLLERS:
            pub = paper.get((sc, ctrl))
            cells = [sc, ctrl]
            for m in ("e_beta", "e_r"):
                ref = None if pub is None else float(getattr(pub, m))
                cells.append("-" if ref is None else f"{ref:.5f}")
                for r in cars:
                    v = float(r.runs[(sc, ctrl)].row[m])
                    cells.append(f"{v:.5f}" + ("" if ref is None else f" ({v / ref:.2f}x)"))
            for r in cars:
                row = r.runs[(sc, ctrl)].row
                cells.append("yes" if row["stable"] else f"no, {row['t_loss_s']:.3f} s")
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def bounds_section(cars, number: int) -> list[str]:
    """Which of the paper's yaw-rate errors a car can reach at all (docs/paper.md section 3)."""
    import numpy as np

    from evdiff.experiments.published import paper_table2

    paper = {(r.scenario, r.controller): r for r in paper_table2().itertuples(index=False)}
    lines = [f"## {number}. What each car can reach at all", "",
             "After an instantaneous step of r* the yaw rate can rise no faster than M_max / Iz, M_max the largest "
             "yaw moment the four tyres can produce together (each tyre at the peak of its friction ellipse, mu_max "
             "Fz, at its distance from the mass centre, over every share of the weight among the wheels). So the "
             "integral of abs(r* - r) over the window is at least (r*)^2 Iz / (2 M_max), and e_r, its mean over the "
             "window, at least that over the window's length (docs/paper.md section 3). A sine starts from r* = 0 "
             "and asks a yaw moment of at most Iz max abs(dr*/dt), so this argument puts no floor under its errors, "
             "and none under e_beta.", "",
             "| car | test | r* (rad/s) | Iz (kg m^2) | M_max (N m) | rise time (s) | integral bound (rad) | "
             "window (s) | e_r bound (rad/s) | paper's PID e_r (rad/s) | evdiff's PID e_r (rad/s) | "
             "largest Iz abs(dr/dt) in the runs (N m) |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in cars:
        for sc, b in r.step_bounds.items():
            pub = paper.get((sc, PROPOSED))
            peak = max(float(np.max(np.abs(np.gradient(run.solution["yaw_rate_radps"], run.solution.t))))
                       for (s, _), run in r.runs.items() if s == sc) * b.yaw_inertia_kgm2
            lines.append(f"| `{r.label}` | {sc} | {b.delta_r_radps:.3f} | {b.yaw_inertia_kgm2:g} | "
                         f"{b.max_yaw_moment_Nm:.0f} | {b.rise_time_s:.4f} | {b.integral_rad:.5f} | {b.window_s:g} | "
                         f"{b.e_r_radps:.5f} | {'-' if pub is None else f'{pub.e_r:.5f}'} | "
                         f"{r.runs[(sc, PROPOSED)].row['e_r']:.5f} | {peak:.0f} |")
    lines.append("")
    for r in cars:
        for sc, b in r.step_bounds.items():
            pub = paper.get((sc, PROPOSED))
            if pub is None:
                continue
            text = (f"`{r.label}`, {SCENARIO_LABELS[sc]}: the paper's proposed e_r = {pub.e_r:.4f} rad/s against a "
                    f"floor of {b.e_r_radps:.4f} rad/s over evdiff's {b.window_s:g} s window: ")
            if pub.e_r < b.e_r_radps:
                text += (f"no controller can reach it on this car ({b.e_r_radps / pub.e_r:.2f} times the paper's "
                         f"number at the least); it would take a window of at least {b.window_needed_s(pub.e_r):.1f} s "
                         "to average the unavoidable error down to it, so the paper's mean is over a longer "
                         "window or its step is not instantaneous, or its car can yaw faster (a larger M_max / Iz) than this one.")
            else:
                text += "the bound does not rule it out."
            others = [c for c in CONTROLLERS if c != PROPOSED and (sc, c) in paper]
            above = [c for c in others if paper[(sc, c)].e_r >= b.e_r_radps]
            if above:
                text += (" The baselines' " + ", ".join(f"{paper[(sc, c)].e_r:.4f}" for c in above)
                         + " rad/s lie above the floor.")
            lines += [text, ""]
    return lines


def window_intro() -> list[str]:
    return [
        "Whether a car keeps the paper's qualitative results, and over how much road grip: with less grip the "
        "methods that should hold may lose the car, with more Ackermann may no longer spin. Each car's 12 runs "
        "are repeated at road_friction_scale (the tyre's LMUX = LMUY scale) "
        + ", ".join(f"{s:+.1%}" for s in W.GRIP_STEPS if s) + " from its own, and at each the following are "
        f"checked ({CHECK} = holds; numbers in `<car>/grip_window.csv`):", "",
        *(f"- **{k}**: {text};" for k, text in W.CHECKS.items()), "",
        "The *window* is the run of scanned grip values around the car's own at which all four hold; its true "
        "edges lie between its last value and the next scanned one.", ""]


def _extents(win) -> str:
    """Over how much grip around the car's own each check holds, on its own, in words:
    between which scanned values, and where its edge lies (between a value and the next
    one scanned, or beyond the scan)."""
    pts = win.points
    parts = []
    for key in W.CHECKS:
        run = win.extent(key)
        if run is None:
            parts.append(f"{key}: not at the car's own grip")
            continue
        lo, hi = run
        low = (f"from {pts[lo].road_friction_scale:g} (fails at {pts[lo - 1].road_friction_scale:g})" if lo > 0
               else f"from {pts[lo].road_friction_scale:g} or below (the scan's end)")
        high = (f"to {pts[hi].road_friction_scale:g} (fails at {pts[hi + 1].road_friction_scale:g})"
                if hi < len(pts) - 1 else f"to {pts[hi].road_friction_scale:g} or above (the scan's end)")
        parts.append(f"{key} {low} {high}")
    return "Each result on its own, around the car's own grip: " + "; ".join(parts) + "."


def window_section(win, label: str) -> list[str]:
    """One car's grip scan: checks (rows) x grip (columns) and its window in words."""
    pts = win.points
    head = "| road_friction_scale | " + " | ".join(f"{p.road_friction_scale:g}" + (" (as run)" if p.own else "")
                                                for p in pts) + " |"
    lines = [head, "|---|" + ":---:|" * len(pts)]
    for key in W.CHECKS:
        lines.append(f"| {key} | " + " | ".join(CHECK if p.checks[key] else CROSS for p in pts) + " |")
    lines.append("| **all four** | " + " | ".join(CHECK if p.holds else CROSS for p in pts) + " |")
    lines.append("| claims reproduced | " + " | ".join(f"{p.claims_held}/{win.n_claims}" for p in pts) + " |")
    lines.append("| stable runs | " + " | ".join(f"{p.stable_runs}/{len(SCENARIOS) * len(CONTROLLERS)}"
                                                for p in pts) + " |")
    lines.append("")
    lines.append(_extents(win))
    lines.append("")
    w = win.window
    if w is None:
        failed = [k for k, ok in next(p for p in pts if p.own).checks.items() if not ok]
        held = [f"{p.road_friction_scale:g}" for p in pts if p.holds]
        lines.append(f"`{label}` does not keep all four at its own grip ({win.own_scale:g}; it misses "
                     + ", ".join(failed) + ")" + (f"; they hold at {', '.join(held)}." if held else
                                                  ", nor at any scanned grip."))
    else:
        lo, hi = w
        i_lo = next(i for i, p in enumerate(pts) if p.road_friction_scale == lo)
        i_hi = next(i for i, p in enumerate(pts) if p.road_friction_scale == hi)
        ends = []
        if i_lo > 0:
            ends.append(f"below {pts[i_lo - 1].road_friction_scale:g} "
                        + ", ".join(k for k, ok in pts[i_lo - 1].checks.items() if not ok) + " fails")
        if i_hi < len(pts) - 1:
            ends.append(f"at {pts[i_hi + 1].road_friction_scale:g} "
                        + ", ".join(k for k, ok in pts[i_hi + 1].checks.items() if not ok) + " fails")
        open_end = i_lo == 0 or i_hi == len(pts) - 1
        lines.append(f"`{label}` keeps all four from road_friction_scale {lo:g} to {hi:g}: a window "
                     f"{'at least ' if open_end else ''}{hi - lo:.3g} wide, {(hi - lo) / win.own_scale:.1%} of its "
                     f"grip ({'; '.join(ends) if ends else 'it reaches both ends of the scan'}).")
    lines.append("")
    return lines


def limiter_note(points, label: str) -> str:
    """Which way the wheel-slip limiter is in ``points``' columns of car ``label`` and which
    column to read the toggled one against."""
    toggle = next(p for p in points if p.toggles_limit)
    own = "off" if toggle.slip_limit else "on"
    partner = S.limiter_partner(points)
    against = (f"read it against `{partner.label}`, the same grip and split with the limiter {own}"
               if partner is not None else
               f"no other column has its grip and split ({toggle.front_fraction:.2f} is not one of the grid's "
               "front shares), so it shows the limiter together with that change")
    return (f"Its wheel-slip limiter is {own} in every column but `{toggle.label}`, which turns it "
            f"{'on' if toggle.slip_limit else 'off'}: {against}.")


def sensitivity_matrix(sens, results) -> list[str]:
    """Claims (rows) x grid points (columns), ✓ where the claim holds."""
    pts = sens.points
    head = "| claim | " + " | ".join(p.label + (" (as run)" if sens.own[p.label] else "") for p in pts) + " |"
    lines = [head, "|---|" + ":---:|" * len(pts)]
    for i, c in enumerate(results):
        cells = [CHECK if sens.claims[p.label][i].holds else CROSS for p in pts]
        lines.append(f"| {c.id} | " + " | ".join(cells) + " |")
    stable = [sum(1 for r in sens.runs[p.label].values() if r.row["stable"]) for p in pts]
    held = [sum(1 for c in sens.claims[p.label] if c.holds) for p in pts]
    lines.append("| claims reproduced | " + " | ".join(f"{h}/{len(results)}" for h in held) + " |")
    lines.append("| stable runs | " + " | ".join(f"{s}/{len(sens.runs[p.label])}" for s, p in zip(stable, pts)) + " |")
    rows = [("equal torque: steady beta, 0.1 rad step (rad)", "equal-torque", "beta_tail", "{:+.4f}"),
            ("equal torque: steady r/r*, 0.1 rad step", "equal-torque", None, "{:.3f}"),
            ("side-slip PID: steady inner slip, 0.1 rad step", PROPOSED, "slip_ratio_inner_tail", "{:+.4f}")]
    for title, ctrl, key, fmt in rows:
        cells = []
        for p in pts:
            row = sens.runs[p.label][("step-0.1", ctrl)].row
            value = _ratio(row) if key is None else row[key]
            cells.append(fmt.format(value) + ("" if row["stable"] else " (lost)"))
        lines.append(f"| {title} | " + " | ".join(cells) + " |")
    return lines


# --------------------------------------------------------------------- physics helpers
def _beta_zero_speed(lin) -> float | None:
    """Speed at which the linear model's passive beta/delta crosses zero (bisection)."""
    lo, hi = 2.0, 60.0
    f_lo, f_hi = lin.with_speed(lo).beta_per_delta, lin.with_speed(hi).beta_per_delta
    if f_lo * f_hi > 0:
        return None
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f_mid = lin.with_speed(mid).beta_per_delta
        if f_lo * f_mid <= 0:
            hi = mid
        else:
            lo, f_lo = mid, f_mid
    return 0.5 * (lo + hi)


def _rig_mu(vehicle) -> float:
    """mu_y of the vehicle's tyre on the test rig (road_friction_scale 1) at the static rear
    load, at the file's pressure."""
    rig = vehicle.magic_formula(road_friction_scale=1.0)
    return float(rig.peak_friction(float(static_loads(vehicle)[2]))[1])


def _row(runs, sc, c):
    return runs[(sc, c)].row


def _lost_rows(runs_by_label: dict) -> list[tuple[str, dict]]:
    out = []
    for label, runs in runs_by_label.items():
        for run in runs.values():
            if not run.row["stable"]:
                out.append((label, run.row))
    return out


def _demand_g(scenario, wheelbase) -> float:
    """Neutral-steer lateral acceleration the test asks for at its peak steer (g)."""
    return scenario.speed_mps ** 2 * abs(scenario.amplitude_rad) / wheelbase / G


def physics_section(vehicle, runs, results, sens, label: str | None = None) -> list[str]:
    """The physics behind one car's verdicts, written from its runs' numbers (no heading;
    ``label`` names the car in the lead-ins of its lists)."""
    who = f"`{label}`" if label else "this car"
    lines = []
    v = runs[(SCENARIOS[0], CONTROLLERS[0])].solution.scenario.speed_mps
    static = static_loads(vehicle)
    fz_rear = float(static[2])
    tyre = vehicle.magic_formula()
    kw = {} if vehicle.tyre.pressure_Pa is None else {"pressure": vehicle.tyre.pressure_Pa}
    mux_r, muy_r = (float(x) for x in tyre.peak_friction(fz_rear, **kw))
    muy_f = float(tyre.peak_friction(float(static[0]), **kw)[1])
    rig = _rig_mu(vehicle)
    steps = [sc for sc in SCENARIOS if sc.startswith("step")]

    # (a) what the tests demand
    demand = {sc: _demand_g(runs[(sc, PROPOSED)].solution.scenario, vehicle.wheelbase_m) for sc in SCENARIOS}
    reached = {sc: max(_row(runs, sc, c)["peak_abs_ay_g"] for c in CONTROLLERS) for sc in SCENARIOS}
    rear_use = {sc: max(_row(runs, sc, c)["peak_friction_use_rear"] for c in CONTROLLERS) for sc in SCENARIOS}
    lo, hi = S.ASPHALT_SCALE
    room = "room" if max(rear_use.values()) < 1.0 else "no room left"
    lines += [
        f"**What the tests ask.** At vx = {v:g} m/s the neutral-steer lateral acceleration vx^2 delta / l at the "
        "peak steer is " + ", ".join(f"{demand[sc]:.2f} g ({SCENARIO_LABELS[sc]})" for sc in SCENARIOS) + ". "
        f"With this vehicle's tyre (road_friction_scale {vehicle.tyre.road_friction_scale:g}) the peak friction "
        f"coefficients at the static loads are mu_y {muy_f:.2f} front / {muy_r:.2f} rear and mu_x {mux_r:.2f} rear, "
        f"so the car has {room}: the largest |ay| reached in each test is "
        + ", ".join(f"{reached[sc]:.2f} g" for sc in SCENARIOS)
        + ", and the largest friction use of the rear tyres (load-weighted, 1 = on the friction ellipse) is "
        + ", ".join(f"{rear_use[sc]:.2f}" for sc in SCENARIOS) + ". "
        f"On a road with {lo:g}-{hi:g} of the rig grip (a slick on dry asphalt) mu_y would be "
        f"{lo * rig:.2f}-{hi * rig:.2f}: the paper's tests are then limit manoeuvres, taken at or beyond the "
        "grip of the car. Lateral load transfer takes the inner rear wheel of this light car down to "
        f"{min(_row(runs, sc, c)['min_inner_fz_ratio'] for sc in SCENARIOS for c in CONTROLLERS):.0%} of its "
        "static load here" + (f" and to {_grid_min_inner(sens):.0%} across the sensitivity grid." if sens is not None
                              else "."),
        "",
    ]
    front_sat = [sc for sc in SCENARIOS
                 if max(_row(runs, sc, c)["peak_friction_use_front"] for c in CONTROLLERS) >= 0.98]
    if front_sat:
        lines += [f"The front tyres reach their peak (friction use >= 0.98) in "
                  f"{', '.join(SCENARIO_LABELS[s] for s in front_sat)}: a steer step or a large steer puts the "
                  "full angle on the front slip angles before the car has yawed.", ""]

    # (b) passive side slip and balance
    lin = LinearModel.from_vehicle(vehicle, v)
    vzero = _beta_zero_speed(lin)
    et_beta = {sc: _row(runs, sc, "equal-torque")["beta_tail"] for sc in steps}
    lin_beta = {sc: lin.beta_per_delta * runs[(sc, PROPOSED)].solution.scenario.amplitude_rad for sc in steps}
    et_ratio = {sc: _ratio(_row(runs, sc, "equal-torque")) for sc in steps}
    lin_ratio = lin.yaw_rate_per_delta / lin.neutral_yaw_rate_per_delta
    text = ("**Passive side slip and balance.** With equal torque (an open differential) the steady side slip is "
            + ", ".join(f"{et_beta[sc]:+.4f} rad ({SCENARIO_LABELS[sc]})" for sc in steps)
            + "; the linear roll model (static loads) predicts "
            + ", ".join(f"{lin_beta[sc]:+.4f} rad" for sc in steps) + ". ")
    if vzero is not None:
        text += (f"Its beta-zero speed, where the passive beta/delta changes sign, is {vzero:.1f} m/s, "
                 f"{'above' if vzero > v else 'below'} the test speed. ")
    text += ("In steady cornering beta = lr r / vx - alpha_rear: positive (velocity left of the heading in a "
             "left turn) while the rear tyres need less slip angle than lr r / vx, negative when they need more "
             "(higher speed, or rear tyres nearing their limit: the approach to a spin). A positive beta the "
             "side-slip controller removes by yawing the car more, braking the inner rear wheel; a negative one by "
             "yawing it less, driving the inner rear wheel, the one lateral load transfer has unloaded. "
             f"The linear model is almost neutral (r/r* = {lin_ratio:.3f}), the nonlinear car with equal torque "
             "settles at " + ", ".join(f"r/r* = {et_ratio[sc]:.3f} ({SCENARIO_LABELS[sc]})" for sc in steps)
             + f": with {vehicle.suspension.roll_stiffness_front_fraction:.0%} of the roll stiffness at the front, "
             "the front axle takes most of the load transfer, and the load-sensitive tyres lose cornering force "
             "there.")
    if sens is not None:
        share = _balance_by_share(sens, vehicle)
        if share:
            text += (" Across the grid (at this vehicle's grip) the equal-torque 0.1 rad step settles at "
                     + ", ".join(f"r/r* = {r:.3f} (front share {f:g}{', lost' if not ok else ''})"
                                 for f, r, ok in share) + ".")
        pos = [p.label for p in sens.points if _stable_row(sens, p, "equal-torque")
               and _stable_row(sens, p, "equal-torque")["beta_tail"] > 0]
        neg = [p.label for p in sens.points if _stable_row(sens, p, PROPOSED)
               and _stable_row(sens, p, PROPOSED)["slip_ratio_inner_tail"] < 0]
        link = "exactly" if pos == neg else "not exactly"
        text += (" The sign of the passive beta decides what the controller does with the inner wheel in the "
                 f"steady 0.1 rad step: passive beta > 0 at {', '.join(pos) or 'no grid point'}; the side-slip "
                 f"PID's steady inner slip < 0 (braking) at {', '.join(neg) or 'no grid point'} ({link} the same "
                 "points). Elsewhere it drives the inner wheel.")
    lines += [text, ""]

    # (c) zero side slip fixes the yaw rate (E17, E31)
    dfx = lin.dT_star_per_delta / vehicle.wheels.radius_m
    r_beta0 = lin.steady_state(1.0, dfx)["yaw_rate_radps"] / lin.neutral_yaw_rate_per_delta
    pid = {sc: _ratio(_row(runs, sc, PROPOSED)) for sc in steps}
    ack = {sc: _ratio(_row(runs, sc, "ackermann")) for sc in steps}
    lines += [
        "**Zero side slip fixes the yaw rate.** Side slip and yaw rate are coupled (E17, E31): once beta is "
        f"held at zero, r is what the car's balance gives. The linear model puts it at {r_beta0:.2f} r*; in "
        "the nonlinear runs (load transfer, load-sensitive tyres, camber) the side-slip PID settles at "
        + ", ".join(f"r = {pid[sc]:.3f} r* ({SCENARIO_LABELS[sc]})" for sc in steps)
        + ". The Ackermann method drives the rear wheels at the speeds of the kinematic yaw rate "
        "vr tan(delta)/l, which is r* within the small-angle error, and reaches r = "
        + ", ".join(f"{ack[sc]:.3f} r* ({SCENARIO_LABELS[sc]})" for sc in steps)
        + ". Whether the proposed method is also closest to r* (and several times better in e_r) therefore "
        "depends on how near this car's zero-beta yaw rate lies to neutral steer, not on the controller's gains.",
        "",
    ]

    # (d) what limits the side-slip controller
    rows = {sc: _row(runs, sc, PROPOSED) for sc in SCENARIOS}
    first = vehicle.powertrain.motor_names[0]
    motor = getattr(vehicle.powertrain.motors, first)
    limit_v = float(motor_torque_limits(vehicle, first, [v / vehicle.wheels.radius_m])[0])  # free rolling at v
    worst = max(SCENARIOS, key=lambda sc: rows[sc]["peak_abs_torque_difference_Nm"])
    at_limit = max(rows[sc]["motor_limit_fraction"] for sc in SCENARIOS)
    text = ("**What limits the side-slip controller.** Its torque difference peaks at "
            f"{rows[worst]['peak_abs_torque_difference_Nm']:.0f} N m ({SCENARIO_LABELS[worst]}); each motor can give "
            f"{limit_v:.0f} N m at {v:g} m/s (the smaller of its {motor.torque_cap_Nm:g} N m cap and "
            f"{motor.peak_power_W / 1000:g} kW at the wheel speed), and a motor is at that limit for "
            + ", ".join(f"{rows[sc]['motor_limit_fraction']:.0%}" for sc in SCENARIOS) + " of the four windows. ")
    text += ("The motors are not what bounds it here; " if at_limit < 0.01 else "The motors saturate; besides, ")
    text += ("the inner rear tyre is: its load falls to "
             + ", ".join(f"{rows[sc]['min_inner_fz_ratio']:.0%}" for sc in SCENARIOS)
             + f" of its static {fz_rear:.0f} N and its peak slip ratio is "
             + ", ".join(f"{rows[sc]['peak_inner_slip_ratio']:+.3f}" for sc in SCENARIOS)
             + " in the four tests. A brake or drive torque beyond mu_x Fz R of that wheel locks or flares it; "
             "the paper's controller has no wheel-slip limit, and evdiff's optional one "
             + ("(controllers.slip_limit) was on in these runs."
                if vehicle.controllers.slip_limit.enabled else
                "(controllers.slip_limit) was off in these runs, as in the paper."))
    lines += [text, ""]

    # (e) the claims that fail here
    failed = [c for c in results if not c.holds]
    if failed:
        lines += [f"**The claims {who} does not reproduce:**", ""]
        yaw = [c.id for c in failed if c.id in YAW_CLAIMS]
        if yaw:
            row = _row(runs, "step-0.1", PROPOSED)
            lines += [f"{', '.join(f'`{y}`' for y in yaw)} turn on one number: holding beta at zero sets r "
                      f"(linear model: {r_beta0:.2f} r*; nonlinear 0.1 rad step: {_ratio(row):.3f} r*), while the "
                      "Ackermann method imposes a yaw rate near r*; see 'Zero side slip fixes the yaw rate'.", ""]
        for c in failed:
            lines.append(f"- `{c.id}`: " + _explain(c, runs, sens, r_beta0))
        lines.append("")

    # (f) the lost runs, anywhere in the study
    lost = _lost_rows(sens.runs) if sens is not None else _lost_rows({"as run": runs})
    if lost:
        lines += _lost_paragraph(lost, sens, fz_rear, (min(demand.values()), max(demand.values())), who)
    return lines


def _ratio(row) -> float:
    target = row["yaw_rate_target_tail"]
    return row["yaw_rate_tail"] / target if abs(target) > 1e-9 else 0.0


def _grid_min_inner(sens) -> float:
    return min(run.row["min_inner_fz_ratio"] for runs in sens.runs.values() for run in runs.values())


def _stable_row(sens, point, controller, scenario="step-0.1"):
    row = sens.runs[point.label][(scenario, controller)].row
    return row if row["stable"] else None


def _balance_by_share(sens, vehicle) -> list[tuple[float, float, bool]]:
    mu = vehicle.tyre.road_friction_scale
    out = []
    for p in sens.points:
        if p.lky == 1.0 and not p.toggles_limit and p.road_friction_scale == mu:
            row = sens.runs[p.label][("step-0.1", "equal-torque")].row
            out.append((p.front_fraction, _ratio(row), bool(row["stable"])))
    return sorted(out)


def _points_where(sens, claim_id, holds=True) -> list[str]:
    if sens is None:
        return []
    return [p.label for p in sens.points if next(c for c in sens.claims[p.label] if c.id == claim_id).holds == holds]


def _explain(c, runs, sens, r_beta0) -> str:
    where = _points_where(sens, c.id)
    at = (f" It holds at the grid points {', '.join(where)}." if where else
          " It holds at no point of the sensitivity grid." if sens is not None else "")
    if c.id.endswith("ack-diverges"):
        row = _row(runs, c.scenario, "ackermann")
        return (f"the Ackermann car stays stable: peak |beta| {row['peak_abs_side_slip_rad']:.4f} rad, peak rear friction use "
                f"{row['peak_friction_use_rear']:.2f}, so its rear axle keeps a reserve of "
                f"{max(0.0, 1 - row['peak_friction_use_rear']):.0%} of its grip. Imposing the Ackermann wheel speeds "
                "spins a car only when the rear axle has no reserve left." + at)
    if c.id == "sine0.13-et-between":
        ack = _row(runs, "sine-0.13", "ackermann")
        et = _row(runs, "sine-0.13", "equal-torque")
        state = "stable" if ack["stable"] else "lost"
        return (f"{c.numbers_text()}. The Ackermann run is {state} (e_beta {ack['e_beta']:.3g} rad, e_r "
                f"{ack['e_r']:.3g} rad/s against equal torque's {et['e_beta']:.3g} rad, {et['e_r']:.3g} rad/s); the "
                "paper's order needs a diverging Ackermann car, see sine0.13-ack-diverges." + at)
    if c.id in YAW_CLAIMS:
        return f"{c.numbers_text()} (the zero-side-slip yaw rate, above)." + at
    return f"{c.numbers_text()}." + at


def _lost_paragraph(lost, sens, fz_rear, demand, who="this car") -> list[str]:
    lines = [
        f"**The runs of {who} lost in the study** (all grid points; t after the steer onset; the inner driven wheel at the "
        "loss: load per unit of static load, slip ratio, motor torque and the torque its load could carry, "
        "mu_x Fz R; the largest load-weighted friction use of the rear tyres):",
        "",
        "| point | test | method | cause | t (s) | inner Fz / static | inner slip | inner torque (N m) | "
        "mu_x Fz R (N m) | peak rear friction use |",
        "|---|---|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for label, r in lost:
        lines.append(
            f"| {label} | {r['scenario']} | {r['controller']} | {r['cause']} | "
            f"{r['t_loss_s'] - r['window_start_s']:.2f} | {r['inner_fz_end_ratio']:.2f} | "
            f"{r['inner_slip_ratio_end']:+.2f} | {r['inner_torque_end_Nm']:+.0f} | "
            f"{r['inner_traction_limit_end_Nm']:.0f} | {r['peak_friction_use_rear']:.2f} |")
    lines.append("")
    wheel = [(lab, r) for lab, r in lost if r["cause"] in ("wheel flare", "wheel lock")]
    slide = [(lab, r) for lab, r in lost if r["cause"] not in ("wheel flare", "wheel lock")]
    if wheel:
        ratios = [r["inner_fz_end_ratio"] for _, r in wheel]
        over = sum(1 for _, r in wheel if abs(r["inner_torque_end_Nm"]) > r["inner_traction_limit_end_Nm"])
        who = sorted({r["controller"] for _, r in wheel})
        flare = sum(1 for _, r in wheel if r["cause"] == "wheel flare")
        driving = sum(1 for _, r in wheel if r["inner_torque_end_Nm"] > 0)
        text = (f"{len(wheel)} runs ended with the inner driven wheel flaring or locking ({flare} flares, {driving} "
                f"with the wheel driven), by {', '.join(CONTROLLER_LABELS.get(w, w) for w in who)}. At the loss "
                f"that wheel carried {min(ratios):.0%} to {max(ratios):.0%} of its static {fz_rear:.0f} N, and in "
                f"{over} of the {len(wheel)} its motor torque exceeded mu_x Fz R, the most its load could carry: "
                f"lateral load transfer at {demand[0]:.1f}-{demand[1]:.1f} g unloads the inner rear wheel, and any "
                "torque above what it can carry spins it up (or locks it).")
        if sens is not None:
            per_share = {}
            point_of = {p.label: p for p in sens.points}
            for lab, _ in wheel:
                f = point_of[lab].front_fraction
                per_share[f] = per_share.get(f, 0) + 1
            shares = sorted({p.front_fraction for p in sens.points})
            counts = [per_share.get(f, 0) for f in shares]
            text += (" Flares and locks per front share of the roll stiffness: "
                     + ", ".join(f"{f:g}: {n}" for f, n in zip(shares, counts)) + ".")
            if all(a >= b for a, b in zip(counts, counts[1:])) and counts[0] > counts[-1]:
                text += (" They fall as the front share grows: the more of the roll stiffness the rear axle "
                         "carries, the more of the load transfer falls on the driven wheels.")
        lines += [text, ""]
    if slide:
        who = sorted({r["controller"] for _, r in slide})
        use = [r["peak_friction_use_rear"] for _, r in slide]
        lines += [
            f"{len(slide)} runs spun or slid out ({', '.join(CONTROLLER_LABELS.get(w, w) for w in who)}), at the "
            f"grid points {', '.join(sorted({lab for lab, _ in slide}))}: the rear tyres reached a friction use of "
            f"{min(use):.2f} to {max(use):.2f}, i.e. the rear axle saturated.",
            "",
        ]
    return lines


# ---------------------------------------------------------------------------- report
def estimated_intro() -> list[str]:
    """What the estimated-side-slip section shows (once, for all cars)."""
    from evdiff.experiments.runs import ESTIMATED

    controller, sensors, estimator = ESTIMATED
    return [f"The paper's controller sees the true side slip. No production sensor measures it. Here `{controller}` "
            f"runs on `{sensors}` sensors (an automotive inertial cluster and wheel-speed sensors with their "
            f"noise, bias, rate and delay; docs/sensing.md), with the side slip and speed from the `{estimator}` "
            "estimator, in the paper's four tests (numbers in `estimated_side_slip.csv` of each car's folder).", ""]


def estimated_table(runs, estimated) -> list[str]:
    """One car's runs on estimated side slip, beside its runs on the truth."""
    from evdiff.experiments.runs import ESTIMATED

    controller = ESTIMATED[0]
    lines = ["| test | e_beta, true states | e_beta, estimated | e_r, true states | e_r, estimated | "
             "RMS / peak error of the estimate (rad) | stable |",
             "|---|---|---|---|---|---|---|"]
    for row in estimated:
        true = runs[(row["scenario"], controller)].row
        stable = "yes" if row["stable"] else f"no: {row['cause']} at {row['t_loss_s']:.2f} s"
        lines.append(f"| {row['scenario']} | {true['e_beta']:.5f} | {row['e_beta']:.5f} | {true['e_r']:.4f} | "
                     f"{row['e_r']:.4f} | {row['beta_estimate_rms_error_rad']:.4f} / "
                     f"{row['beta_estimate_peak_error_rad']:.4f} | {stable} |")
    held = sum(1 for r in estimated if r["stable"])
    worst = max(r["e_beta"] / max(runs[(r["scenario"], controller)].row["e_beta"], 1e-12) for r in estimated)
    lines += ["", f"It holds the car in {held} of {len(estimated)} tests, with an e_beta of up to {worst:.1f} times "
              "its e_beta on true states.", ""]
    return lines


def car_heading(car) -> str:
    return f"### `{car.label}`"


def _paper_summary(paper_claims) -> str:
    decided = {cid: c for cid, c in paper_claims.items() if c is not None}
    held = [cid for cid, c in decided.items() if c.holds]
    text = (f"The paper's own Table 2 holds enough numbers to decide {len(decided)} of the {len(paper_claims)} claims "
            f"by the same criteria; it supports {len(held)} of them"
            + (f" ({', '.join(f'`{h}`' for h in held)})" if held else ""))
    failed = [c for c in decided.values() if not c.holds]
    if failed:
        text += ", and not " + "; ".join(f"`{c.id}` ({c.numbers_text()})" for c in failed)
    return text + "."


def unique_paragraphs(lines: list[str]) -> list[str]:
    """The report with every paragraph (a block between blank lines) said once: a block that
    repeats one above it word for word (two cars with the same numbers) is replaced by a
    pointer to the first, naming the headings of both."""
    out, seen, heading, block = [], {}, "the top", []

    def flush():
        text = "\n".join(block).strip()
        if text and not text.startswith("#"):
            if text in seen:
                first = " ".join(text.split()[:6])
                out.append(f"(The paragraph beginning \"{first} ...\" reads the same here, under {heading}, "
                           f"as under {seen[text]}.)")
            else:
                seen[text] = heading
                out.extend(block)
        else:
            out.extend(block)
        block.clear()

    for line in lines:
        if line.strip() == "":
            flush()
            out.append(line)
        elif line.startswith("#"):
            flush()
            heading = line.lstrip("#").strip()
            out.append(line)
        else:
            block.append(line)
    flush()
    return out


def write_report(path, *, cars, paper_claims, wall_time_s) -> Path:
    """Write REPORT.md for the cars of :func:`evdiff.experiments.reproduce.reproduce`:
    results first (Table 2 and the claims beside the paper's, what each car can reach),
    then the grip window, the sensitivity, the physics, the figures, estimated side slip, and last the
    parameters."""
    from evdiff import __version__

    path = Path(path)
    n_sens = [len(r.sensitivity.points) for r in cars if r.sensitivity is not None]
    lines = [
        "# evdiff reproduce: Electric Vehicle Side-Slip Control via Electronic Differential",
        "",
        f"evdiff {__version__}; " + ", ".join(f"`{r.label}` ({vehicle_origin(r.vehicle, r.vehicle_path)})"
                                               for r in cars)
        + f"; {len(SCENARIOS) * len(CONTROLLERS)} runs per car ({len(SCENARIOS)} tests x {len(CONTROLLERS)} methods)"
        + (f" plus {n_sens[0]} sensitivity points" if n_sens else "") + f"; run and drawn in {wall_time_s:.1f} s. "
        "Each car's files are in its own folder (`<car>/runs.csv`, `<car>/figures/` ...).",
        "",
    ]
    for r in cars:
        n_ok = sum(1 for c in r.claims if c.holds)
        lines += [f"**`{r.label}`: {n_ok} of {len(r.claims)} claims of the paper (docs/metrics.md section 6) are "
                  "reproduced**" + (": not " + ", ".join(f"`{c.id}`" for c in r.claims if not c.holds)
                                    if n_ok < len(r.claims) else "") + ".", ""]
    lines += [_paper_summary(paper_claims) + " The verdicts follow from the criteria in section 2 applied to each "
              "run's numbers (`<car>/runs.csv`) and to the paper's table.", ""]
    lines += [
        "## 1. Table 2 beside the paper (E34-E36)",
        "",
        "e_beta = mean |beta| and e_r = mean |r* - r| over the metric window (the 5 s after a step, the 6 s of "
        "a sine), r* = vx delta / l. The paper's Table 2 lists the 0.1 rad step and the 0.1 sine; beside each of "
        "its numbers stands each car's, with the ratio car / paper. "
        "A lost run (stable = no) is averaged over the part it lived; t_loss_s is measured from t = 0 "
        "(the steer starts at 1 s). The same table is in `table2.csv`, all metrics in `<car>/runs.csv`.",
        "",
    ]
    lines += table2_side_by_side(cars).rstrip("\n").split("\n")
    lines += ["", "## 2. The paper's claims", "", "How a claim is decided (thresholds fixed in the code of "
              "`evdiff.experiments.claims`; no run's numbers feed back into them). The column "
              f"\"{PAPER_COLUMN}\" applies the same criterion to the paper's own numbers, where its table holds "
              "what the criterion reads (its Table 2 runs all keep the car):", ""]
    lines += [f"- {rule}" for rule in C.rules()]
    lines.append("")
    lines += claims_table(cars, paper_claims)
    lines.append("")
    lines += bounds_section(cars, 3)
    lines += ["## 4. The grip window: claims and stability against road grip", ""]
    if all(r.window is None for r in cars):
        lines += ["Not run (`--no-sensitivity`).", ""]
    else:
        lines += window_intro()
        for r in cars:
            lines += [car_heading(r), ""] + (["Not run.", ""] if r.window is None else window_section(r.window, r.label))
    lines += ["## 5. Sensitivity to what the paper does not give", ""]
    if all(r.sensitivity is None for r in cars):
        lines += ["Not run (`--no-sensitivity`).", ""]
    else:
        lines += [
            "Columns: road_friction_scale / roll_stiffness_front_fraction (the damping split set equal); "
            f"the column marked LKY scales the tyre's cornering stiffness by LKY = {S.LKY_VARIATION:g} at the "
            f"vehicle's own grip and split; the last one, beyond the paper, is dry-asphalt grip "
            f"({S.SLIP_LIMIT_SCALE:g}) at the vehicle's own split with evdiff's optional wheel-slip limiter "
            "(controllers.slip_limit) turned the other way from the car's own setting (marked 'slip limit on' or "
            "'off'); every other column keeps the car's own setting, so that column beside the one of the same grip "
            "and split shows what the limiter does. Grid: "
            f"friction {', '.join(f'{x:g}' for x in S.FRICTION_SCALES)} of the rig fit (1.0 = as fitted; "
            f"{S.ASPHALT_SCALE[0]:g}-{S.ASPHALT_SCALE[1]:g} is nearer a slick on dry asphalt) x front share "
            f"{', '.join(f'{x:g}' for x in S.FRONT_FRACTIONS)}. {CHECK} = claim reproduced at that point "
            "(same criteria, all 12 runs repeated there; numbers in `<car>/sensitivity_runs.csv`).",
            "",
        ]
        for r in cars:
            lines += [car_heading(r), ""]
            if r.sensitivity is None:
                lines += ["Not run.", ""]
                continue
            lines += [f"Rig grip of `{r.label}`: mu_y {_rig_mu(r.vehicle):.2f} at the static rear load. "
                      + limiter_note(r.sensitivity.points, r.label), ""]
            lines += sensitivity_matrix(r.sensitivity, r.claims)
            lines.append("")
    lines += ["## 6. Why: the physics behind the verdicts", ""]
    for r in cars:
        lines += [car_heading(r), ""]
        lines += physics_section(r.vehicle, r.runs, r.claims, r.sensitivity, r.label)
    lines += ["## 7. Figures", "",
              "The analogues of the paper's Figures 6-19: for each test, the signals the paper plots (docs/metrics.md "
              "section 6), the three methods overlaid; the files are named by test and signal.", ""]
    for r in cars:
        lines += [car_heading(r), "", "| file | shows |", "|---|---|"]
        lines += [f"| `{r.folder}/figures/{f.file}` | {_cell(f.caption)} |" for f in r.figures]
        lines.append("")
    if any(r.estimated for r in cars):
        lines += ["## 8. The paper's controller on estimated side slip", ""] + estimated_intro()
        for r in cars:
            if r.estimated:
                lines += [car_heading(r), ""] + estimated_table(r.runs, r.estimated)
    lines += parameters_section(cars, 9)
    path.write_text("\n".join(unique_paragraphs(lines)) + "\n")
    return path


def _rows(text: str):
    for line in text.splitlines():
        yield [x.strip() for x in re.split(r"(?<!\\)\|", line)[1:-1]]


def parse_claims_table(text: str) -> dict[str, dict[str, str]]:
    """``{column: {claim id: verdict}}`` read back from a REPORT.md's claims table (for
    checks): one column per car (its label) and :data:`PAPER_COLUMN` (supports / does not
    support / does not suffice)."""
    ids = {c.id for c in C.CLAIMS}
    header, out = None, {}
    for cells in _rows(text):
        if len(cells) > 5 and cells[:2] == ["claim", "test"]:
            header = [c.strip("`") for c in cells[4:]]
            out = {h: {} for h in header}
        elif header and cells and cells[0] in ids and len(cells) == len(header) + 4:
            for h, v in zip(header, cells[4:]):
                out[h][cells[0]] = v.strip("*")
    return out


def section_of(text: str, number: int, label: str | None = None) -> str:
    """The text of section ``number`` of a REPORT.md, or of its subsection for car ``label``."""
    start = text.index(f"\n## {number}. ")
    end = text.find("\n## ", start + 1)
    part = text[start:end if end >= 0 else len(text)]
    if label is None:
        return part
    head = f"\n### `{label}`\n"
    i = part.index(head)
    j = part.find("\n### ", i + 1)
    return part[i:j if j >= 0 else len(part)]


def parse_sensitivity_matrix(text: str, label: str | None = None) -> tuple[list[str], dict[str, list[bool]]]:
    """(column labels, {claim id: [holds per column]}) read back from a REPORT.md's
    sensitivity section (of car ``label``; the first car's if None)."""
    part = section_of(text, 5)
    if label is not None:
        part = section_of(text, 5, label)
    ids = {c.id for c in C.CLAIMS}
    labels, rows = [], {}
    for cells in _rows(part):
        if cells and cells[0] == "claim" and len(cells) > 1:
            if labels:
                break  # the next car's matrix
            labels = [c.replace(" (as run)", "") for c in cells[1:]]
        elif labels and cells and cells[0] in ids and all(x in (CHECK, CROSS) for x in cells[1:]) and len(cells) > 1:
            rows[cells[0]] = [x == CHECK for x in cells[1:]]
    return labels, rows
