"""Scenarios as data: built-ins, user YAML, tables, and clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from evdiff.errors import ScenarioError
from evdiff.scenarios import builtin_names, load_scenario, paper_scenarios, step


def test_builtins_are_the_papers_four():
    assert builtin_names() == ["sine-0.1", "sine-0.13", "step-0.1", "step-0.12"]
    amps = {s.name: (s.kind, s.amplitude_rad, s.speed_mps) for s in paper_scenarios()}
    assert amps["step 0.12 rad"] == ("step", 0.12, 15.0)
    sine = load_scenario("sine-0.13")
    assert sine.frequency_Hz == pytest.approx(1 / 6)  # 0.13 sin(pi t / 3)
    assert sine.steer(1.0 + 1.5) == pytest.approx(0.13)


def test_step_ramp_and_onset():
    sc = step(0.1, onset_s=1.0, ramp_s=0.2)
    np.testing.assert_allclose(sc.steer(np.array([0.5, 1.1, 1.2, 3.0])), [0.0, 0.05, 0.1, 0.1])
    assert sc.total_duration_s == 6.0


def test_user_yaml_and_table(tmp_path):
    p = tmp_path / "dlc.yaml"
    p.write_text("name: my table\nkind: table\ntimes_s: [0, 1, 2]\nsteer_rad: [0, 0.05, 0]\nspeed_mps: 12\n")
    sc = load_scenario(p)
    assert sc.steer(1.5) == pytest.approx(0.025) and sc.speed_mps == 12


@pytest.mark.parametrize("text, what", [
    ("kind: step\namplitude_rad: 0.1\nspeedy: 3\n", "field 'speedy': unknown key"),
    ("kind: hop\n", "field 'kind'"),
    ("kind: step\namplitude_rad: 2.0\n", "beyond any road-wheel steer angle"),
    ("kind: table\ntimes_s: [0, 0]\nsteer_rad: [0, 1]\n", "strictly increasing"),
    ("kind: step\nspeed_mps: -1\n", "field 'speed_mps'"),
])
def test_bad_scenarios_name_the_file_and_field(tmp_path, text, what):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(ScenarioError) as err:
        load_scenario(p)
    assert str(p) in str(err.value) and what in str(err.value)


def test_unknown_scenario_name():
    with pytest.raises(ScenarioError, match="not a built-in"):
        load_scenario("moose-test")
