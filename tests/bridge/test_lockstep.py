"""The lockstep loop: order of the step, determinism, guards, observers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jsbsim_bridge.pilots.hold import HoldTrim
from jsbsim_bridge.sim.lockstep import I_PHI, Lockstep
from jsbsim_bridge.sim.setup import setup_trimmed


def _fly(seconds: float, **kw):
    s = setup_trimmed()
    loop = Lockstep(s.fdm, s.bound, pilot=HoldTrim(throttle=s.trim.throttle, **kw))
    out = loop.run(seconds)
    return s, loop, out


def test_same_inputs_give_bit_identical_histories():
    _, a, _ = _fly(10.0, roll_cmd=0.0)
    _, b, _ = _fly(10.0, roll_cmd=0.0)
    assert np.array_equal(a.recorder.array(), b.recorder.array())


def test_a_property_written_before_run_acts_on_that_step():
    """JSBSim integrates first: a Cmu written before run() changes that step's moment, and
    the state (roll rate) only one step later."""
    s = setup_trimmed()
    b = s.bound
    s.fdm.run()
    p0 = b.get("p")
    b.set("cmu_port", 0.02)
    s.fdm.run()
    l_on = b.get("l_aero")
    p1 = b.get("p")
    s.fdm.run()
    p2 = b.get("p")
    assert l_on > 100.0  # the moment is there in the step the input was written
    assert abs(p1 - p0) < abs(p2 - p1)  # and the rate responds from the next step on


def test_records_one_row_per_step_with_the_controls():
    s, loop, out = _fly(2.0)
    data = loop.recorder.array()
    assert out.status == "completed"
    assert data.shape == (240, len(loop.columns))
    t = data[:, loop.columns.index("time")]
    np.testing.assert_allclose(np.diff(t), loop.dt, rtol=1e-9)
    assert np.all(data[:, loop.columns.index("throttle")] == pytest.approx(s.trim.throttle))


class _NaNPilot:
    writes_controls = True

    def __init__(self, at: float) -> None:
        self.at = at

    def commands(self, t, x):
        return 0.0, (math.nan if t >= self.at else 0.0), 0.0, 0.75


def test_a_nan_stops_the_run_with_a_named_cause():
    s = setup_trimmed()
    loop = Lockstep(s.fdm, s.bound, pilot=_NaNPilot(1.0))
    out = loop.run(10.0)
    assert out.status == "diverged"
    assert "non-finite" in out.cause
    assert out.end_time_s < 2.0
    # What was recorded before the failure is kept and finite.
    assert len(loop.recorder) > 100
    assert np.all(np.isfinite(loop.recorder.array()[:100]))


class _DivePilot:
    writes_controls = True

    def commands(self, t, x):
        return 0.0, 0.6, 0.0, 0.0  # nose down, engine idle


def test_ground_contact_ends_the_run_with_status_ground():
    s = setup_trimmed(altitude_ft=800.0)
    out = Lockstep(s.fdm, s.bound, pilot=_DivePilot()).run(120.0)
    assert out.status == "ground"
    assert "ground contact" in out.cause
    assert out.end_time_s < 120.0


class _Counter:
    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self.times: list[float] = []

    def observe(self, t, x):
        self.times.append(t)
        assert math.isfinite(x[I_PHI])


def test_observers_are_fed_at_their_own_rate():
    s = setup_trimmed()
    ten_hz, one_hz = _Counter(0.1), _Counter(1.0)
    Lockstep(
        s.fdm, s.bound, pilot=HoldTrim(throttle=s.trim.throttle), observers=[ten_hz, one_hz]
    ).run(5.0)
    assert len(ten_hz.times) == pytest.approx(50, abs=1)
    assert len(one_hz.times) == 5
    assert np.all(np.diff(ten_hz.times) == pytest.approx(0.1, abs=loop_dt()))


def loop_dt() -> float:
    return 1.0 / 120.0


class _Wind:
    def wind_ned(self, n, e, alt, t):
        return 5.0, 0.0, 0.0  # 5 m/s towards north


def test_a_wind_field_is_written_to_jsbsim_each_step():
    s = setup_trimmed()
    loop = Lockstep(
        s.fdm, s.bound, pilot=HoldTrim(throttle=s.trim.throttle), wind=_Wind(), frame=s.frame
    )
    loop.run(1.0)
    assert s.bound.get("wind_north") == pytest.approx(5.0 / 0.3048)
    # A tail wind: the ground speed exceeds the airspeed by about the wind.
    vn = s.bound.get("v_north") * 0.3048
    vt = s.bound.get("vt") * 0.3048
    assert vn - vt == pytest.approx(5.0, abs=0.5)


def test_recorder_block_columns_stay_row_for_row_as_the_table_grows():
    """Columns a compiled model writes in place (the AFC signals) stay aligned with the
    appended ones through flushes and growth past the preallocated capacity."""
    from jsbsim_bridge.sim.recorder import Recorder

    rec = Recorder(["a", "b"], 10, ["c"])
    block = rec.block
    for i in range(2000):
        block[len(rec), 0] = -i
        rec.append((float(i), 2.0 * i))
        if rec.maybe_flush():
            block = rec.block
    data = rec.array()
    assert data.shape == (2000, 3)
    assert np.array_equal(data[:, 0], np.arange(2000))
    assert np.array_equal(rec.column("b"), 2.0 * np.arange(2000))
    assert np.array_equal(rec.column("c"), -np.arange(2000))


def test_the_fused_vortex_and_afc_step_gives_the_separate_calls_history_bit_for_bit():
    """The vortex's injection and the AFC step run as one compiled call after the pilot
    (``fuse_models``); the history is the one of the separate calls in the loop's order."""
    from jsbsim_bridge.pilots.autopilot import Waypoint, autopilot_at_trim
    from jsbsim_bridge.sim.units import FT_TO_M, PSF_TO_PA, RANKINE_TO_K
    from systems.afc import SIGNAL_NAMES, AfcParams, AfcStepper
    from systems.wind import VortexField, VortexWindNed

    def fly(fuse: bool) -> np.ndarray:
        setup = setup_trimmed()
        b = setup.bound
        afc = AfcStepper(
            AfcParams(metering="SVM", cut_in_psig=60.0),
            p1_pa=b.get("p_amb") * PSF_TO_PA,
            t1_k=b.get("t_amb") * RANKINE_TO_K,
        )
        ap = autopilot_at_trim(setup)
        alt = setup.trim.altitude_ft * FT_TO_M
        ap.set_waypoints([Waypoint(north_m=0.0, east_m=-1500.0, alt_m=alt)])
        field = VortexField(vmax_mps=34.8, rc_m=265.0, x0_m=-800.0, y0_m=-900.0)
        loop = Lockstep(
            setup.fdm,
            b,
            pilot=ap,
            afc=afc,
            afc_signal_names=SIGNAL_NAMES,
            wind=VortexWindNed(field),
            frame=setup.frame,
        )
        loop.fuse_models = fuse
        out = loop.run(40.0)
        assert out.status == "completed", out
        assert loop.inject_wind is not None and loop.inject_wind.vortex is not None
        assert loop.recorder is not None
        return loop.recorder.array()

    fused, separate = fly(True), fly(False)
    assert np.array_equal(fused, separate)
    cmu = separate[:, -len(SIGNAL_NAMES) + SIGNAL_NAMES.index("cmu_directional")]
    assert np.ptp(cmu) > 0.0  # the AFC and the vortex did work
