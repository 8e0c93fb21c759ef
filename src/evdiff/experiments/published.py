"""The paper's own numbers beside evdiff's (docs/paper.md sections 1-2).

The paper's Table 2 ships as ``data/paper_table2.csv`` (the published values, with their
citation in the file's header). :func:`with_paper` puts them beside a table of evdiff's
errors with the ratio evdiff / paper; :func:`claims_on_paper` decides each claim of
:mod:`evdiff.experiments.claims` on the paper's own numbers, where they suffice: a claim
whose criterion reads a number the table does not have (a test it does not list, a steady
value, a settling time) is left undecided (None) rather than guessed.
"""

from __future__ import annotations

from pathlib import Path

from evdiff.experiments import claims as C

TABLE2_FILE = Path(__file__).with_name("data") / "paper_table2.csv"
"""The paper's Table 2 as published (scenario, controller, e_beta_rad, e_r_radps)."""

METRICS = ("e_beta", "e_r")


def paper_table2():
    """The paper's Table 2: a DataFrame with columns scenario, controller, e_beta, e_r."""
    import pandas as pd

    df = pd.read_csv(TABLE2_FILE, comment="#")
    return df.rename(columns={"e_beta_rad": "e_beta", "e_r_radps": "e_r"})


def with_paper(table, paper=None):
    """``table`` (scenario, controller, e_beta, e_r, ...) with the paper's value and the ratio
    evdiff / paper beside each error: columns ``e_beta_paper``, ``e_beta_ratio``,
    ``e_r_paper``, ``e_r_ratio`` (empty where the paper gives no number)."""
    paper = paper_table2() if paper is None else paper
    ours = paper[["scenario", "controller", *METRICS]].rename(columns={m: f"{m}_paper" for m in METRICS})
    out = table.merge(ours, on=["scenario", "controller"], how="left")
    cols = list(table.columns)
    for m in METRICS:
        out[f"{m}_ratio"] = out[m] / out[f"{m}_paper"]
        cols.insert(cols.index(m) + 1, f"{m}_paper")
        cols.insert(cols.index(m) + 2, f"{m}_ratio")
    return out[cols]


class NotInTable(LookupError):
    """A claim's criterion asked for a number the paper's table does not give."""


class _Partial(dict):
    def __missing__(self, key):
        raise NotInTable(key)


def paper_records(paper=None) -> dict:
    """The paper's table as the records a claim reads (``{(scenario, controller): row}``),
    holding only what the table gives: e_beta, e_r, and ``stable`` True (the runs of its
    Table 2 all keep the car; it reports divergence only in the 0.12 rad step and the
    0.13 rad sine, for which it gives no numbers)."""
    paper = paper_table2() if paper is None else paper
    out = _Partial()
    for row in paper.itertuples(index=False):
        out[(row.scenario, row.controller)] = _Partial(
            scenario=row.scenario, controller=row.controller, e_beta=float(row.e_beta), e_r=float(row.e_r),
            stable=bool(getattr(row, "stable", True)))
    return out


def claims_on_paper(recs=None) -> dict:
    """``{claim id: ClaimResult or None}``: each claim decided on the paper's own numbers
    (``recs`` from :func:`paper_records`, default the shipped table) by the same criterion as
    evdiff's runs; None where the table does not hold what the criterion reads."""
    recs = paper_records() if recs is None else recs
    out = {}
    for claim in C.CLAIMS:
        try:
            holds, nums = claim.judge(recs)
        except NotInTable:
            out[claim.id] = None
            continue
        out[claim.id] = C.ClaimResult(claim.id, claim.scenario, claim.paper, claim.criterion, bool(holds), nums)
    return out
