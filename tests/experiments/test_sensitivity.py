"""The sensitivity grid's points as vehicle changes (no runs)."""

from __future__ import annotations

import pytest

from evdiff.experiments import sensitivity as S


def _lky_point(vehicle):
    return next(p for p in S.grid(vehicle) if p.lky != 1.0)


def test_lky_point_scales_the_vehicles_own_cornering_stiffness(fsae):
    point = _lky_point(fsae)
    assert point.lky == S.LKY_VARIATION
    car = fsae.replace(**point.changes(fsae))
    assert car.tyre.scaling["LKY"] == pytest.approx(S.LKY_VARIATION)
    assert car.tyre.file == fsae.tyre.file  # the file as it is, no rewritten copy
    assert car.magic_formula().cornering_stiffness(800.0) == pytest.approx(
        S.LKY_VARIATION * fsae.magic_formula().cornering_stiffness(800.0), rel=1e-12)
    stiff = fsae.replace(**{"tyre.scaling.LKY": 1.2})
    assert _lky_point(stiff).changes(stiff)["tyre.scaling.LKY"] == pytest.approx(1.2 * S.LKY_VARIATION)


def test_other_points_leave_the_tyre_scaling_alone(fsae):
    for p in S.grid(fsae):
        if p.lky == 1.0:
            assert "tyre.scaling.LKY" not in p.changes(fsae)
            assert dict(fsae.replace(**p.changes(fsae)).tyre.scaling) == {}
    own = [p for p in S.grid(fsae) if S.is_own_point(p, fsae)]
    assert len(own) == 1 and fsae.replace(**own[0].changes(fsae)) == fsae
