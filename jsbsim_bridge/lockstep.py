"""The fixed-dt lockstep loop: JSBSim and the systems models advanced together.

One step, in the order of ARCHITECTURE.md:

1. read the aircraft state JSBSim produced (bound property nodes, JSBSim units);
2. wind: evaluate the field at the aircraft's position and write JSBSim's wind inputs;
3. pilot/autopilot: roll command (directional Cmu), elevator, rudder, throttle;
4. AFC: advance the pneumatic model by dt with that command and the ambient p, T and
   qbar; write each side's Cmu;
5. ``fdm.run()``;
6. record the step; notify observers at their own rate.

Quantities stay in JSBSim's units inside the loop (no conversion on the hot path) except
for the values handed to the SI models, which are converted with the factors of
:mod:`jsbsim_bridge.units`. The recorded raw columns are converted once when written.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import jsbsim

from jsbsim_bridge.properties import Bound
from jsbsim_bridge.recorder import Recorder

STATE_KEYS: tuple[str, ...] = (
    "lat",
    "lon",
    "h_sl",
    "h_agl",
    "vt",
    "phi",
    "theta",
    "psi",
    "p",
    "q",
    "r",
    "alpha",
    "beta",
    "qbar",
    "p_amb",
    "t_amb",
    "v_north",
    "v_east",
    "v_down",
)
"""Properties read every step, in this order (JSBSim units, see the registry)."""

I_LAT, I_LON, I_H, I_HAGL, I_VT, I_PHI, I_THETA, I_PSI, I_P, I_Q, I_R = range(11)
I_ALPHA, I_BETA, I_QBAR, I_PAMB, I_TAMB, I_VN, I_VE, I_VD = range(11, 19)

GROUND_H_AGL_FT = 4.0
"""The CG is 3.3 ft above the ground on the gear: below 4 ft the aircraft has landed."""

MAX_TAS_FPS = 600.0
"""A true airspeed above this (3x the airframe's Vmax) means the model diverged [ft/s]."""


class Pilot(Protocol):
    """Source of the control inputs each step (a maneuver, a script, an autopilot)."""

    def commands(self, t: float, x: Sequence[float]) -> tuple[float, float, float, float]:
        """Roll command (directional Cmu), elevator, rudder and throttle (normalised).

        ``x`` holds the values of :data:`STATE_KEYS` (JSBSim units) at time ``t`` [s].
        """
        ...


@dataclass(kw_only=True)
class HoldTrim:
    """Hands-off pilot: the controls stay where the trim left them."""

    elevator: float = 0.0
    rudder: float = 0.0
    throttle: float = 0.75

    def commands(self, t: float, x: Sequence[float]) -> tuple[float, float, float, float]:
        """The trim controls, no roll command."""
        return 0.0, self.elevator, self.rudder, self.throttle


class Observer(Protocol):
    """Something fed with state snapshots during a run (the MAVLink endpoint, a UI)."""

    period_s: float

    def observe(self, t: float, x: Sequence[float]) -> None:
        """Receive the state ``x`` (values of :data:`STATE_KEYS`) at time ``t``."""
        ...


@dataclass(kw_only=True)
class RunOutcome:
    """How a run ended."""

    status: str  # "completed", "ground", "diverged", "interrupted"
    end_time_s: float
    steps: int
    cause: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


class Lockstep:
    """JSBSim plus the systems models in one fixed-dt loop.

    Parameters
    ----------
    fdm
        A loaded and trimmed ``jsbsim.FGFDMExec``.
    bound
        Its bound property nodes.
    pilot
        Source of the control inputs.
    extra_columns
        Names of values appended by ``record_extra`` each step after the state columns.
    record_extra
        Called each step after ``fdm.run()``; returns extra values to record.
    observers
        Fed with state snapshots at their own ``period_s``.
    """

    def __init__(
        self,
        fdm: jsbsim.FGFDMExec,
        bound: Bound,
        *,
        pilot: Pilot,
        extra_columns: Sequence[str] = (),
        record_extra: Callable[[], tuple[float, ...]] | None = None,
        observers: Sequence[Observer] = (),
    ) -> None:
        self.fdm = fdm
        self.bound = bound
        self.pilot = pilot
        self.extra_columns = tuple(extra_columns)
        self.record_extra = record_extra
        self.observers = tuple(observers)
        self.dt = fdm.get_delta_t()
        self.recorder: Recorder | None = None

    @property
    def columns(self) -> tuple[str, ...]:
        """Raw columns of the recorder: time, the state, the controls, the extras."""
        return (
            "time",
            *STATE_KEYS,
            "roll_cmd",
            "elevator",
            "rudder",
            "throttle",
            *self.extra_columns,
        )

    def run(self, duration_s: float) -> RunOutcome:
        """Advance for ``duration_s`` seconds or until a guard stops the run.

        A ``KeyboardInterrupt`` ends the run with status ``interrupted``; everything
        recorded so far is kept.
        """
        b = self.bound
        getters = tuple(b.node(k).get_double_value for k in STATE_KEYS)
        set_elev = b.node("elevator").set_double_value
        set_rud = b.node("rudder").set_double_value
        set_thr = b.node("throttle").set_double_value
        time_now = b.node("time").get_double_value
        run = self.fdm.run
        pilot = self.pilot.commands
        extra = self.record_extra
        steps = max(1, round(duration_s / self.dt))
        rec = Recorder(self.columns, steps + 1)
        self.recorder = rec
        append, flush = rec.append, rec.maybe_flush
        observers = [(o, o.period_s) for o in self.observers]
        next_obs = [0.0] * len(observers)
        t = time_now()
        status, cause, done = "completed", "", 0
        try:
            for done in range(steps):  # noqa: B007 - the count is the outcome's
                x = [g() for g in getters]
                if not x[I_VT] < MAX_TAS_FPS or x[I_H] != x[I_H]:
                    status = "diverged"
                    cause = _divergence_cause(x)
                    break
                if x[I_HAGL] < GROUND_H_AGL_FT:
                    status, cause = "ground", f"ground contact at t = {t:.2f} s"
                    break
                roll, elev, rud, thr = pilot(t, x)
                set_elev(elev)
                set_rud(rud)
                set_thr(thr)
                if extra is None:
                    append((t, *x, roll, elev, rud, thr))
                else:
                    append((t, *x, roll, elev, rud, thr, *extra()))
                if observers:
                    for i, (obs, period) in enumerate(observers):
                        if t >= next_obs[i]:
                            obs.observe(t, x)
                            next_obs[i] = t + period
                if not run():
                    status, cause = "diverged", "JSBSim's run() returned false"
                    break
                t = time_now()
                flush()
            else:
                done = steps
        except KeyboardInterrupt:
            status, cause = "interrupted", f"interrupted at t = {t:.2f} s"
        return RunOutcome(status=status, end_time_s=t, steps=done, cause=cause)


def _divergence_cause(x: Sequence[float]) -> str:
    bad = [k for k, v in zip(STATE_KEYS, x, strict=True) if not math.isfinite(v)]
    if bad:
        return f"non-finite state: {', '.join(bad)}"
    return f"true airspeed {x[I_VT]:.0f} ft/s beyond {MAX_TAS_FPS:.0f} ft/s"
