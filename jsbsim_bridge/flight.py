"""Headless runs: set up a trimmed aircraft, fly it in lockstep, write history and summary."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from jsbsim_bridge.errors import AfcsimError
from jsbsim_bridge.loader import DEFAULT_AIRCRAFT, load_aircraft
from jsbsim_bridge.lockstep import HoldTrim, Lockstep, RunOutcome
from jsbsim_bridge.properties import Bound, bind
from jsbsim_bridge.recorder import OutputColumn, prepare_output_dir, write_history_csv, write_json
from jsbsim_bridge.trim import TrimPoint, trim_level
from jsbsim_bridge.units import FPS_TO_MPS, FT_TO_M, MPS_TO_KT, PSF_TO_PA, RANKINE_TO_K
from systems.frames import SURVEY_ORIGIN, LocalFrame


@dataclass(kw_only=True)
class Setup:
    """A loaded, bound and trimmed aircraft ready to fly."""

    fdm: Any
    bound: Bound
    trim: TrimPoint
    frame: LocalFrame


def setup_trimmed(
    *,
    aircraft: str = DEFAULT_AIRCRAFT,
    root: Path | None = None,
    altitude_ft: float = 3000.0,
    throttle: float = 0.75,
    heading_deg: float = 0.0,
    frame: LocalFrame = SURVEY_ORIGIN,
    verbose: bool = False,
) -> Setup:
    """Load ``aircraft``, check its properties, and trim it in level flight."""
    fdm = load_aircraft(aircraft, root=root, verbose=verbose)
    bound = bind(fdm)
    trim = trim_level(
        fdm,
        bound,
        altitude_ft=altitude_ft,
        throttle=throttle,
        heading_deg=heading_deg,
        lat_deg=frame.lat0_deg,
        lon_deg=frame.lon0_deg,
        verbose=verbose,
    )
    return Setup(fdm=fdm, bound=bound, trim=trim, frame=frame)


def _deg(key: str) -> Any:
    return lambda raw: np.degrees(raw[key])


def state_output_columns(frame: LocalFrame) -> list[OutputColumn]:
    """History CSV columns of the aircraft state, converted from the raw JSBSim columns."""

    def north(raw: Mapping[str, np.ndarray]) -> np.ndarray:
        return (raw["lat"] - math.radians(frame.lat0_deg)) * frame.meridional_radius_m

    def east(raw: Mapping[str, np.ndarray]) -> np.ndarray:
        dlon = raw["lon"] - math.radians(frame.lon0_deg)
        return ((dlon + math.pi) % (2 * math.pi) - math.pi) * frame.east_radius_m

    return [
        ("time_s", lambda raw: raw["time"]),
        ("north_m", north),
        ("east_m", east),
        ("altitude_ft", lambda raw: raw["h_sl"]),
        ("altitude_m", lambda raw: raw["h_sl"] * FT_TO_M),
        ("roll_deg", _deg("phi")),
        ("pitch_deg", _deg("theta")),
        ("heading_deg", lambda raw: np.degrees(raw["psi"]) % 360.0),
        ("airspeed_kts", lambda raw: raw["vt"] * FPS_TO_MPS * MPS_TO_KT),
        ("alpha_deg", _deg("alpha")),
        ("beta_deg", _deg("beta")),
        ("p_deg_s", _deg("p")),
        ("q_deg_s", _deg("q")),
        ("r_deg_s", _deg("r")),
        ("ground_speed_north_m_s", lambda raw: raw["v_north"] * FPS_TO_MPS),
        ("ground_speed_east_m_s", lambda raw: raw["v_east"] * FPS_TO_MPS),
        ("qbar_pa", lambda raw: raw["qbar"] * PSF_TO_PA),
        ("ambient_temperature_k", lambda raw: raw["t_amb"] * RANKINE_TO_K),
        ("elevator_cmd_norm", lambda raw: raw["elevator"]),
        ("rudder_cmd_norm", lambda raw: raw["rudder"]),
        ("throttle_cmd_norm", lambda raw: raw["throttle"]),
    ]


def fly_level(
    out_dir: Path,
    *,
    duration_s: float = 120.0,
    aircraft: str = DEFAULT_AIRCRAFT,
    root: Path | None = None,
    altitude_ft: float = 3000.0,
    throttle: float = 0.75,
    verbose: bool = False,
) -> dict[str, Any]:
    """Fly hands-off from a level trim in still air; write history.csv and summary.json.

    Returns
    -------
    dict
        The summary written to ``summary.json``.
    """
    if not (math.isfinite(duration_s) and 0.0 < duration_s <= 3600.0):
        raise AfcsimError(f"duration must be in (0, 3600] s, got {duration_s}")
    out = prepare_output_dir(out_dir)
    s = setup_trimmed(
        aircraft=aircraft, root=root, altitude_ft=altitude_ft, throttle=throttle, verbose=verbose
    )
    pilot = HoldTrim(elevator=0.0, rudder=0.0, throttle=s.trim.throttle)
    loop = Lockstep(s.fdm, s.bound, pilot=pilot)
    outcome = loop.run(duration_s)
    return _write_run(out, loop, outcome, s, maneuver="level")


def _write_run(
    out: Path, loop: Lockstep, outcome: RunOutcome, s: Setup, maneuver: str
) -> dict[str, Any]:
    assert loop.recorder is not None
    data = loop.recorder.array()
    raw = {name: data[:, i] for i, name in enumerate(loop.columns)}
    write_history_csv(out / "history.csv", state_output_columns(s.frame), raw)
    h = raw["h_sl"]
    if len(h) == 0:  # a guard stopped the run before its first step
        h = np.array([s.trim.altitude_ft])
        raw = {**raw, "phi": np.zeros(1), "psi": np.zeros(1), "time": np.zeros(1)}
    summary = {
        "status": outcome.status,
        "cause": outcome.cause,
        "maneuver": maneuver,
        "aircraft": s.fdm.get_model_name(),
        "duration_s": float(outcome.end_time_s - raw["time"][0]),
        "dt_s": loop.dt,
        "trim": s.trim.as_dict(),
        "max_altitude_deviation_ft": float(np.max(np.abs(h - s.trim.altitude_ft))),
        "max_abs_bank_deg": float(np.degrees(np.max(np.abs(raw["phi"])))),
        "min_altitude_ft": float(np.min(h)),
        "final_heading_deg": float(np.degrees(raw["psi"][-1]) % 360.0),
    }
    write_json(out / "summary.json", summary)
    return summary
