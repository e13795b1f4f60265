"""The planners' prediction of the flown track: routes whose corners are feasible but
whose flown track is not, the way out at a route's end, the escape's side."""

from __future__ import annotations

import math

import numpy as np
import pytest

from systems.survey.kinematic import G0
from systems.survey.planning.common import (
    AircraftFix,
    PlannerSettings,
    TrackerModel,
    route_of,
)
from systems.survey.planning.feasibility import keep_out
from systems.survey.planning.moves import escape
from systems.survey.planning.prediction import (
    estimated_wind,
    predict_route,
    predict_way_out,
    route_is_safe,
)
from systems.wind import reference_vortex

FIELD = reference_vortex()
KEEP = keep_out(FIELD.model(), FIELD.theta(), 45.0, 2.0 / 3.0)
ST = PlannerSettings()
RADIUS_M = 45.0**2 / (G0 * math.tan(math.radians(25.0)))  # 443 m


def _fix(north, east, course_deg, bank_deg=0.0):
    return AircraftFix(
        agent=0, north_m=north, east_m=east, course_rad=math.radians(course_deg), t_s=0.0,
        bank_rad=math.radians(bank_deg),
    )  # fmt: skip


def test_the_estimated_wind_is_the_model_wind():
    wind = estimated_wind(FIELD.model(), FIELD.theta())
    emb = reference_vortex(embedded=True)
    wind_e = estimated_wind(emb.model(), emb.theta())
    for n, e in [(600.0, -300.0), (-2000.0, 50.0), (10.0, 900.0)]:
        assert wind(n, e, 0.0) == pytest.approx(tuple(float(x) for x in FIELD.wind(n, e)))
        assert wind_e(n, e, 0.0) == pytest.approx(tuple(float(x) for x in emb.wind(n, e)))


def test_a_straight_route_is_flown_straight_in_still_air():
    still = keep_out(FIELD.model(), np.array([0.0, 265.0, 0.0, 1e6]), 45.0, 2.0 / 3.0)
    fix = _fix(0.0, 0.0, 90.0)
    route = route_of(0, [0.0, 0.0], [400.0, 800.0], ST)
    flown, end = predict_route(fix, route, estimated_wind(still.model, still.theta), ST)
    assert np.abs(flown.north).max() < 1e-9
    assert end.east_m == pytest.approx(800.0, abs=0.5 * 45.0)  # within an Euler step
    assert end.t_s == pytest.approx(800.0 / 45.0, abs=0.5)


def test_a_reversal_is_flown_on_the_turn_circle_of_the_bank_limit():
    """A route that doubles back: the point mass turns on a circle of radius V^2 / (g tan
    25 deg) = 443 m in still air, so the track reaches about twice that to the side."""
    still = keep_out(FIELD.model(), np.array([0.0, 265.0, 0.0, 1e6]), 45.0, 2.0 / 3.0)
    fix = _fix(0.0, 0.0, 0.0)
    route = route_of(0, [-400.0, -800.0], [-50.0, -50.0], ST)  # back, a little to the left
    flown, _ = predict_route(fix, route, estimated_wind(still.model, still.theta), ST)
    assert -np.min(flown.east) == pytest.approx(2.0 * RADIUS_M, rel=0.12)
    assert np.max(flown.north) > 0.5 * RADIUS_M


def test_a_route_with_feasible_corners_that_turns_into_the_keep_out_is_refused():
    """1100 m east of the centre, flying south; the route doubles back north a little to
    the west: every waypoint is 1 km or more from the centre, but the turn onto it,
    towards the centre, takes the aircraft to about 1100 - 2 x 443 = 214 m from it."""
    fix = _fix(0.0, 1100.0, 180.0)
    route = route_of(0, [300.0, 700.0, 1100.0], [1000.0, 1000.0, 1000.0], ST)
    assert KEEP.feasible(route.array()[:, 0], route.array()[:, 1]).all()
    flown, _ = predict_route(fix, route, estimated_wind(KEEP.model, KEEP.theta), ST)
    assert np.hypot(flown.north, flown.east).min() < KEEP.radius_m
    assert not route_is_safe(fix, route, KEEP, ST)
    # Doubling back on the outside of the turn is safe.
    outside = route_of(0, [300.0, 700.0, 1100.0], [1200.0, 1200.0, 1200.0], ST)
    assert route_is_safe(fix, outside, KEEP, ST)


def test_a_route_that_ends_with_no_way_out_is_refused():
    """A route straight at the centre that stops 550 m from it: every point it flies is
    outside the 463 m keep-out, but from its end a turn either way comes within about
    sqrt(107^2 + 443^2) = 456 m of the centre; stopping 900 m out leaves a way out."""
    wind = estimated_wind(KEEP.model, KEEP.theta)
    fix = _fix(-2000.0, 0.0, 0.0)
    short = route_of(0, [-1200.0, -550.0], [0.0, 0.0], ST)
    flown, end = predict_route(fix, short, wind, ST)
    assert KEEP.feasible(flown.north, flown.east).all()
    for side in (1, -1):
        out = predict_way_out(end, KEEP, wind, ST, side)
        assert not KEEP.feasible(out.north, out.east).all()
    assert not route_is_safe(fix, short, KEEP, ST)
    assert route_is_safe(fix, route_of(0, [-1400.0, -900.0], [0.0, 0.0], ST), KEEP, ST)


def test_a_slow_roll_makes_a_turn_wider():
    """The roll-in (the bank rate-limited to reach 25 deg in roll_in_s = 7 s): the same
    reversal overshoots the corner farther, by some of the 315 m flown in 7 s."""
    still = keep_out(FIELD.model(), np.array([0.0, 265.0, 0.0, 1e6]), 45.0, 2.0 / 3.0)
    wind = estimated_wind(still.model, still.theta)
    fix = _fix(0.0, 0.0, 0.0)
    route = route_of(0, [-400.0, -800.0], [-50.0, -50.0], ST)
    quick, _ = predict_route(fix, route, wind, ST)
    slow_st = PlannerSettings(roll_in_s=7.0)
    slow, _ = predict_route(fix, route, wind, slow_st)
    assert np.max(slow.north) > np.max(quick.north) + 100.0
    # The prediction starts from the bank the aircraft holds: 25 deg to the right takes
    # 7 s to roll out, and the track curves right first.
    banked, _ = predict_route(_fix(0.0, 0.0, 0.0, bank_deg=25.0), route, wind, slow_st)
    assert banked.east[banked.t <= 6.0].max() > 20.0
    assert slow.east[slow.t <= 6.0].max() <= 0.0


def test_the_escape_turns_away_from_the_centre():
    """Flying north 700 m west of the centre (the centre on the right): the escape turns
    left, on the lattice (steps of 400 m), and its predicted track stays outside the
    keep-out."""
    fix = _fix(0.0, -700.0, 0.0)
    route = escape(fix, ST, KEEP)
    wp = route.array()
    assert wp[0, 1] < -700.0  # the first waypoint is to the left (west)
    legs = np.diff(np.r_[[[fix.north_m, fix.east_m]], wp], axis=0)
    np.testing.assert_allclose(np.hypot(legs[:, 0], legs[:, 1]), ST.step_m)
    assert np.hypot(wp[-1, 0], wp[-1, 1]) > 700.0 + ST.step_m
    assert route_is_safe(fix, route, KEEP, ST)


def test_the_escape_that_turns_towards_the_centre_is_refused():
    """Heading straight at the centre from 1100 m with a 30 deg heading limit: steering
    away is a reversal the lattice turns towards one side by 30 deg a step; whichever
    route the escape sends, its predicted track stays outside the keep-out, and the
    route keeps to the heading limit."""
    st = PlannerSettings(heading_limit_rad=math.radians(30.0))
    fix = _fix(-1100.0, 0.0, 0.0)
    route = escape(fix, st, KEEP)
    wind = estimated_wind(KEEP.model, KEEP.theta)
    flown, _ = predict_route(fix, route, wind, st)
    assert np.hypot(flown.north, flown.east).min() > KEEP.radius_m
    pts = np.r_[[[fix.north_m, fix.east_m]], route.array()]
    courses = np.r_[fix.course_rad, np.arctan2(*np.diff(pts, axis=0).T[::-1])]
    turns = (np.diff(courses) + math.pi) % (2.0 * math.pi) - math.pi
    assert np.all(np.abs(turns) <= math.radians(30.0) + 1e-9)


def test_the_tracker_model_refuses_bad_values():
    with pytest.raises(ValueError, match="dt_s"):
        TrackerModel(dt_s=0.0)
    with pytest.raises(ValueError, match="l1_period_s"):
        TrackerModel(l1_period_s=-1.0)
    with pytest.raises(ValueError, match="l1_range_m"):
        TrackerModel(l1_range_m=(500.0, 100.0))
