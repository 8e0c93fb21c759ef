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


@pytest.mark.parametrize("limit", [False, True])
def test_the_limiter_keeps_the_cars_own_setting_but_at_one_point(fsae, limit):
    """A car with its own wheel-slip limiter on (fsae-ev-paper) must not be read with it
    off: every point keeps the car's setting, and exactly one turns it the other way, at
    dry-asphalt grip, beside a point that differs from it only in the limiter; the report
    names that column."""
    from evdiff.experiments import report as R

    car = fsae.replace(**{"controllers.slip_limit.enabled": limit})
    points = S.grid(car)
    toggles = [p for p in points if p.toggles_limit]
    assert len(toggles) == 1 and toggles[0].slip_limit is (not limit)
    assert toggles[0].road_friction_scale == S.SLIP_LIMIT_SCALE
    for p in points:
        assert car.replace(**p.changes(car)).controllers.slip_limit.enabled is (p.slip_limit)
        assert p.slip_limit is (limit if not p.toggles_limit else not limit)
    partner = S.limiter_partner(points)
    assert partner is not None and partner.changes(car) == {
        **toggles[0].changes(car), "controllers.slip_limit.enabled": limit}
    assert len({p.label for p in points}) == len(points)
    note = R.limiter_note(points, "car")
    assert f"`{toggles[0].label}`" in note and f"`{partner.label}`" in note
    assert f"is {'on' if limit else 'off'} in every column" in note
    # a car whose own split is not on the grid: no partner, and the note says so
    odd = car.replace(**{"suspension.roll_stiffness_front_fraction": 0.52,
                         "suspension.roll_damping_front_fraction": 0.52})
    assert S.limiter_partner(S.grid(odd)) is None
    assert "no other column" in R.limiter_note(S.grid(odd), "odd")
