"""Helpers of the sweep tests: tiny specs of short runs (2 s: ~5 ms each)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import yaml

# the test controllers (sweep_test_controllers:Class) are imported by name, here and in the
# worker processes (the forkserver takes this process's sys.path)
if str(Path(__file__).parent) not in sys.path:
    sys.path.insert(0, str(Path(__file__).parent))


def tiny_spec(**extra) -> dict:
    spec = {
        "name": "tiny",
        "vehicle": "fsae-ev",
        "controllers": ["equal-torque", "side-slip-pid"],
        "scenario": {"kind": "step", "amplitude_rad": 0.08, "speed_mps": 15.0, "duration_s": 2.0,
                     "onset_s": 0.5, "window_s": 1.5},
        "grid": {"scenario.amplitude_rad": [0.05, 0.1]},
    }
    spec.update(extra)
    return spec


@pytest.fixture(name="tiny_spec")
def tiny_spec_fixture():
    """tiny_spec(**changes) -> a spec mapping: 2 controllers x 2 amplitudes, 2-s runs."""
    return tiny_spec


@pytest.fixture
def write_spec(tmp_path):
    """write_spec(mapping_or_text, name) -> path of a YAML spec file in tmp_path."""

    def write(content, name="spec.yaml"):
        p = tmp_path / name
        p.write_text(content if isinstance(content, str) else yaml.safe_dump(content, sort_keys=False))
        return p

    return write
