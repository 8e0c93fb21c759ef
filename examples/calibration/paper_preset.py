"""Make the preset fsae-ev-paper from a fit of paper.yaml (README, "Calibration"):

    evdiff calibrate examples/calibration/paper.yaml --out out/calib-paper --executor serial
    python examples/calibration/paper_preset.py out/calib-paper

It takes the fit's best.yaml (the spec's car, fsae-ev-slip-limit.yaml: fsae-ev with the
wheel-slip limiter on, with the fitted values put in), names the car fsae-ev-paper, says
where it comes from, and shortens each fitted value's mark to ``# fitted: ...`` with its
bounds and fsae-ev's value, then writes
src/evdiff/parameters/presets/fsae-ev-paper.yaml.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PRESET = ROOT / "src" / "evdiff" / "parameters" / "presets" / "fsae-ev-paper.yaml"
HEADER = """\
# fsae-ev-paper: fsae-ev (the paper's car, Fu et al., Table 1) with the values the paper does not
# give fitted to the paper's own results: its Table 2 (e_beta, e_r within 2x, and their orderings)
# and its stability verdicts (Ackermann loses the car in the 0.12 rad step and the 0.13 rad sine,
# the other methods hold). Lines marked "fitted" are the fit's; one other value differs from
# fsae-ev: the wheel-slip limiter is on (controllers.slip_limit; docs/calibration.md section 8:
# without it the 1.8 g tests lift the inner rear wheel and any drive torque spins it up). Every
# other value is fsae-ev's, with its reason. Regenerate (README, "Calibration"):
#   evdiff calibrate examples/calibration/paper.yaml --out out/calib-paper --executor serial
#   python examples/calibration/paper_preset.py out/calib-paper
"""
SOURCE = ('source: "fsae-ev (Table 1 of Fu, Hoseinnezhad, Bab-Hadiashar & Jazar, IJEHV 6(2), 2014) with the '
          'values the paper leaves open fitted by evdiff calibrate to its Table 2 and stability results '
          '(examples/calibration/paper.yaml), wheel-slip limiter on"')
MARK = re.compile(r"# fitted(?: \(was ([^)]*)\))?: targets .*?, bounds (\[[^\]]*\])(, NOT identified by the targets)?$")


def preset_text(best: str) -> str:
    lines = best.splitlines()
    lines = [ln for ln in lines if not ln.startswith("# paper: ")]  # best.yaml's own header
    while lines and lines[0].startswith("#"):  # fsae-ev's header: replaced by ours
        lines.pop(0)
    out = []
    for ln in lines:
        if ln.startswith("name: "):
            ln = "name: fsae-ev-paper"
        elif ln.startswith("source: "):
            ln = SOURCE
        ln = MARK.sub(lambda m: f"# fitted: examples/calibration/paper.yaml, bounds {m.group(2)}; fsae-ev: "
                                f"{m.group(1) or 'not set (the tyre file, 1)'}{m.group(3) or ''}", ln)
        out.append(ln)
    return HEADER + "\n".join(out) + "\n"


def main(argv: list[str]) -> None:
    if len(argv) != 2:
        raise SystemExit("usage: python examples/calibration/paper_preset.py OUT_DIR_OF_THE_FIT")
    best = Path(argv[1]) / "best.yaml"
    if not best.is_file():
        raise SystemExit(f"{best}: no such file (run evdiff calibrate examples/calibration/paper.yaml first)")
    PRESET.write_text(preset_text(best.read_text()))
    print(f"wrote {PRESET.relative_to(ROOT)}")


if __name__ == "__main__":
    main(sys.argv)
