"""Each qualitative claim of docs/metrics.md section 6 as a small function of the run results.

A claim reads the rows of the 12 runs (``{(scenario, controller): row}``, the columns of
``runs.csv``: the E34-E36 metrics and the features of
:func:`evdiff.experiments.runs.run_features`) and returns whether it holds and the
numbers that decide it. The criteria are explicit and fixed here; no run's numbers feed
back into them:

- **settles**: the run is stable, and over the last ``TAIL_S`` (0.5) s of its window
  max abs(d beta/dt) < :data:`SETTLE_DBETA` and max abs(dr/dt) < :data:`SETTLE_DR`;
- **settles quickly**: settles, and beta stays in its settling band (max(10 % of its peak,
  0.5 mrad) about the final value) from at most :data:`QUICK_S` s after the step on;
- **diverges**: the run lost stability (``stable`` False: side slip, spin, wheel lock or
  flare, speed collapse);
- **smallest / closest / best**: ranks first by the metric, where a lost run ranks behind
  every stable one (its error is averaged over the part it lived, so a small number from a
  short life must not win);
- **understeer**: steady yaw rate below (1 - :data:`UNDERSTEER_MARGIN`) r*;
- **almost exactly neutral steer**: steady yaw rate within :data:`NEUTRAL_TOL` of r*;
- **several times better**: a ratio of errors >= :data:`SEVERAL` (a lost baseline counts
  as beaten);
- **small slip**: peak abs(inner slip ratio) <= :data:`SMALL_SLIP` (about where a tyre's
  longitudinal force peaks).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from evdiff.experiments.paper import (
    CONTROLLER_LABELS, CONTROLLERS, PROPOSED, SETTLE_BAND_FRACTION, SETTLE_BAND_MIN_RAD, TAIL_S,
)

SETTLE_DBETA = 0.005  # rad/s: beta drifts by less than 2.5 mrad over the 0.5 s tail
SETTLE_DR = 0.02  # rad/s^2: yaw rate drifts by less than 0.01 rad/s over the tail
QUICK_S = 2.0  # s: within the first 40 % of the 5-s window the paper plots
NEUTRAL_TOL = 0.05  # 5 % of r*
UNDERSTEER_MARGIN = 0.01  # 1 % of r*: smaller deficits are within the speed loop's wander
SEVERAL = 2.0
SMALL_SLIP = 0.10

ET, ACK, PID = "equal-torque", "ackermann", PROPOSED
SHORT = {ET: "ET", ACK: "Ack", PID: "PID"}


@dataclass(frozen=True)
class Claim:
    """One statement of the paper and how evdiff decides it."""

    id: str
    scenario: str
    paper: str
    criterion: str
    judge: Callable[[dict], tuple[bool, dict]]


@dataclass
class ClaimResult:
    id: str
    scenario: str
    paper: str
    criterion: str
    holds: bool
    numbers: dict

    @property
    def verdict(self) -> str:
        return "reproduced" if self.holds else "not reproduced"

    def numbers_text(self) -> str:
        return "; ".join(f"{k} {_fmt(v)}" for k, v in self.numbers.items())

    def as_dict(self) -> dict:
        return {"id": self.id, "scenario": self.scenario, "paper": self.paper, "criterion": self.criterion,
                "holds": self.holds, "verdict": self.verdict, "numbers": self.numbers}


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


# ----------------------------------------------------------------------------- helpers
def _rank_key(row, metric):
    return (0 if row["stable"] else 1, float(row[metric]))


def _ranking(recs, scenario, metric) -> list[str]:
    return sorted(CONTROLLERS, key=lambda c: _rank_key(recs[(scenario, c)], metric))


def _settles(row) -> bool:
    return bool(row["stable"]) and row["tail_max_abs_dbeta_dt"] < SETTLE_DBETA and row["tail_max_abs_dr_dt"] < SETTLE_DR


def _yaw_ratio(row) -> float:
    target = row["yaw_rate_target_tail"]
    return row["yaw_rate_tail"] / target if abs(target) > 1e-9 else 0.0


def _smallest(scenario, metric):
    def judge(recs):
        order = _ranking(recs, scenario, metric)
        nums = {f"{metric} {SHORT[c]}": float(recs[(scenario, c)][metric]) for c in CONTROLLERS}
        lost = [SHORT[c] for c in CONTROLLERS if not recs[(scenario, c)]["stable"]]
        nums["lost"] = ", ".join(lost) if lost else "none"
        return order[0] == PID, nums
    return judge


def _diverges(scenario, controller):
    def judge(recs):
        row = recs[(scenario, controller)]
        nums = {"stable": bool(row["stable"]), "cause": row["cause"]}
        if not row["stable"]:
            nums["t_loss s"] = float(row["t_loss_s"])
        nums["peak abs beta rad"] = float(row["peak_abs_side_slip_rad"])
        nums["peak rear friction use"] = float(row["peak_friction_use_rear"])
        return not row["stable"], nums
    return judge


def _settle_numbers(row, label) -> dict:
    return {f"{label} stable": bool(row["stable"]),
            f"{label} tail max abs dbeta/dt rad/s": float(row["tail_max_abs_dbeta_dt"]),
            f"{label} tail max abs dr/dt rad/s2": float(row["tail_max_abs_dr_dt"])}


# ------------------------------------------------------------------------------ claims
def _step01_settle(recs):
    nums, ok = {}, True
    for c in CONTROLLERS:
        row = recs[("step-0.1", c)]
        quick = _settles(row) and 0.0 <= row["beta_settling_time_s"] <= QUICK_S
        ok &= quick
        nums.update(_settle_numbers(row, SHORT[c]))
        nums[f"{SHORT[c]} beta settling time s"] = float(row["beta_settling_time_s"])
    return ok, nums


def _step01_neutral(recs):
    row = recs[("step-0.1", PID)]
    ratio = _yaw_ratio(row)
    return bool(row["stable"]) and abs(ratio - 1.0) <= NEUTRAL_TOL, {
        "PID steady r rad/s": float(row["yaw_rate_tail"]), "r* rad/s": float(row["yaw_rate_target_tail"]),
        "PID r/r*": ratio}


def _step01_understeer(recs):
    nums, ok = {}, True
    for c in (ET, ACK):
        row = recs[("step-0.1", c)]
        ratio = _yaw_ratio(row)
        ok &= bool(row["stable"]) and ratio < 1.0 - UNDERSTEER_MARGIN
        nums[f"{SHORT[c]} r/r*"] = ratio
    return ok, nums


def _step01_inner_slip(recs):
    pid = recs[("step-0.1", PID)]
    k_pid = float(pid["slip_ratio_inner_tail"])
    k_base = {c: float(recs[("step-0.1", c)]["slip_ratio_inner_tail"]) for c in (ET, ACK)}
    peak = abs(float(pid["peak_inner_slip_ratio"]))
    ok = k_pid < 0 and all(abs(k_pid) > abs(k) for k in k_base.values()) and peak <= SMALL_SLIP
    nums = {"PID steady inner slip": k_pid}
    nums.update({f"{SHORT[c]} steady inner slip": k for c, k in k_base.items()})
    nums["PID peak abs inner slip"] = peak
    return ok, nums


def _step012_et_several(recs):
    et, pid = recs[("step-0.12", ET)], recs[("step-0.12", PID)]
    ratio = float(et["e_beta"]) / max(float(pid["e_beta"]), 1e-12)
    ok = _settles(et) and bool(pid["stable"]) and ratio >= SEVERAL
    nums = _settle_numbers(et, "ET")
    nums.update({"e_beta ET": float(et["e_beta"]), "e_beta PID": float(pid["e_beta"]), "ratio ET/PID": ratio})
    return ok, nums


def _step012_pid_settles(recs):
    row = recs[("step-0.12", PID)]
    nums = _settle_numbers(row, "PID")
    nums["PID beta settling time s"] = float(row["beta_settling_time_s"])
    return _settles(row), nums


def _sine013_pid_best(recs):
    ok = recs[("sine-0.13", PID)]["stable"]
    nums = {"PID stable": bool(ok)}
    for metric in ("e_beta", "e_r"):
        order = _ranking(recs, "sine-0.13", metric)
        ok = ok and order[0] == PID
        nums.update({f"{metric} {SHORT[c]}": float(recs[("sine-0.13", c)][metric]) for c in CONTROLLERS})
    return bool(ok), nums


def _sine013_et_between(recs):
    ok, nums = True, {}
    for metric in ("e_beta", "e_r"):
        order = _ranking(recs, "sine-0.13", metric)
        ok &= order == [PID, ET, ACK]
        nums[f"{metric} order"] = " < ".join(SHORT[c] for c in order)
    nums["Ack stable"] = bool(recs[("sine-0.13", ACK)]["stable"])
    return ok, nums


def _several_times(metric):
    def judge(recs):
        ok, nums = True, {}
        for sc in ("step-0.1", "sine-0.1"):
            pid = recs[(sc, PID)]
            ok &= bool(pid["stable"])
            for c in (ET, ACK):
                base = recs[(sc, c)]
                ratio = float(base[metric]) / max(float(pid[metric]), 1e-12)
                ok &= (not base["stable"]) or ratio >= SEVERAL
                nums[f"{sc} {SHORT[c]}/PID"] = ratio
        return ok, nums
    return judge


_SETTLE_TEXT = (f"stable; over the last {TAIL_S:g} s max abs(dbeta/dt) < {SETTLE_DBETA:g} rad/s and "
                f"max abs(dr/dt) < {SETTLE_DR:g} rad/s^2")
_RANK_TEXT = "ranks first by {m} (a lost run ranks behind every stable one)"

CLAIMS: tuple[Claim, ...] = (
    Claim("step0.1-settle", "step-0.1", "all three methods settle quickly",
          f"each: {_SETTLE_TEXT}; beta inside its settling band within {QUICK_S:g} s of the step",
          _step01_settle),
    Claim("step0.1-beta", "step-0.1", "the proposed method gives the smallest side slip",
          "PID " + _RANK_TEXT.format(m="e_beta"), _smallest("step-0.1", "e_beta")),
    Claim("step0.1-neutral", "step-0.1", "its yaw rate is almost exactly the neutral-steer value",
          f"PID stable and steady r within {NEUTRAL_TOL:.0%} of r*", _step01_neutral),
    Claim("step0.1-understeer", "step-0.1", "both baselines understeer",
          f"equal torque and Ackermann stable with steady r < {1 - UNDERSTEER_MARGIN:g} r*", _step01_understeer),
    Claim("step0.1-inner-slip", "step-0.1",
          "the proposed method's inner-wheel slip ratio is negative, larger in magnitude, but small",
          "PID steady inner slip < 0, larger in magnitude than both baselines'; "
          f"PID peak abs(inner slip) <= {SMALL_SLIP:g}",
          _step01_inner_slip),
    Claim("step0.12-et-several", "step-0.12", "equal torque settles with several times the proposed side slip",
          f"equal torque settles ({_SETTLE_TEXT}), PID stable, e_beta(ET)/e_beta(PID) >= {SEVERAL:g}",
          _step012_et_several),
    Claim("step0.12-ack-diverges", "step-0.12", "the Ackermann method diverges (the car spins)",
          "Ackermann run lost stability", _diverges("step-0.12", ACK)),
    Claim("step0.12-pid-settles", "step-0.12", "the proposed method settles (after a short oscillation)",
          f"PID: {_SETTLE_TEXT}", _step012_pid_settles),
    Claim("step0.12-pid-closest", "step-0.12", "the proposed method is closest to r*",
          "PID " + _RANK_TEXT.format(m="e_r"), _smallest("step-0.12", "e_r")),
    Claim("sine0.1-beta", "sine-0.1", "proposed: smallest side slip",
          "PID " + _RANK_TEXT.format(m="e_beta"), _smallest("sine-0.1", "e_beta")),
    Claim("sine0.1-yaw", "sine-0.1", "proposed: closest to r*",
          "PID " + _RANK_TEXT.format(m="e_r"), _smallest("sine-0.1", "e_r")),
    Claim("sine0.13-ack-diverges", "sine-0.13", "Ackermann diverges",
          "Ackermann run lost stability", _diverges("sine-0.13", ACK)),
    Claim("sine0.13-pid-best", "sine-0.13", "the proposed method stays stable and best",
          "PID stable and " + _RANK_TEXT.format(m="e_beta and by e_r"), _sine013_pid_best),
    Claim("sine0.13-et-between", "sine-0.13", "equal torque in between",
          "order PID < ET < Ack by e_beta and by e_r (lost runs last)", _sine013_et_between),
    Claim("table2-beta", "step-0.1, sine-0.1", "Table 2: the proposed method is several times better in e_beta",
          f"PID stable; e_beta(baseline)/e_beta(PID) >= {SEVERAL:g} for both baselines in both tests "
          "(a lost baseline counts as beaten)", _several_times("e_beta")),
    Claim("table2-yaw", "step-0.1, sine-0.1", "Table 2: the proposed method is several times better in e_r",
          f"PID stable; e_r(baseline)/e_r(PID) >= {SEVERAL:g} for both baselines in both tests "
          "(a lost baseline counts as beaten)", _several_times("e_r")),
)


def rules() -> list[str]:
    """The common criteria, in words, with this module's thresholds (for REPORT.md)."""
    return [
        f"**settles**: {_SETTLE_TEXT};",
        f"**settles quickly**: settles, and beta stays in its settling band (max({SETTLE_BAND_FRACTION:.0%} of its "
        f"peak, {SETTLE_BAND_MIN_RAD * 1e3:g} mrad) about its final value) from at most {QUICK_S:g} s "
        "after the step on;",
        "**diverges**: the run lost stability (stable = no: side slip or yaw rate beyond the limit, wheel lock or "
        "flare, speed collapse);",
        "**smallest / closest / best**: ranks first by the metric, where a lost run ranks behind every stable one "
        "(its error is averaged over the part it lived, so a small number from a short life must not win);",
        f"**understeer**: steady yaw rate below {1 - UNDERSTEER_MARGIN:g} r*; "
        f"**almost exactly neutral steer**: steady yaw rate within {NEUTRAL_TOL:.0%} of r*;",
        f"**several times better**: a ratio of errors >= {SEVERAL:g} (a lost baseline counts as beaten);",
        f"**small slip**: peak abs(inner slip ratio) <= {SMALL_SLIP:g}, about where a tyre's longitudinal force peaks;",
        f"**steady** values are means over the last {TAIL_S:g} s of the metric window.",
    ]


def evaluate(recs: dict) -> list[ClaimResult]:
    """Every claim of :data:`CLAIMS` on ``recs`` = ``{(scenario, controller): row}``."""
    out = []
    for claim in CLAIMS:
        holds, nums = claim.judge(recs)
        out.append(ClaimResult(claim.id, claim.scenario, claim.paper, claim.criterion, bool(holds), nums))
    return out


def verdicts(recs: dict) -> dict[str, bool]:
    """``{claim id: holds}``."""
    return {c.id: c.holds for c in evaluate(recs)}


def controller_label(name: str) -> str:
    return CONTROLLER_LABELS.get(name, name)
