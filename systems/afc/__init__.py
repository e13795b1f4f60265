"""AFC (active flow control) roll actuation: pneumatic and compressor model.

Pure Python (``math``, with numpy/scipy only outside the hot path), SI units inside, no clock
and no global state. The physics is ``shared/spec/afc.md``; the chosen values and the
calibration are in ``docs/afc_model.md``.

The bridge's use
----------------
>>> from systems.afc import AfcParams, AfcStepper, SIGNAL_NAMES
>>> params = AfcParams(metering="VAM", cut_in_psig=60.0)        # or "SVM", "EAM"
>>> afc = AfcStepper(params, p1_pa=90_812.0, t1_k=282.21)       # armed, tank full (180 psig)
>>> cmu_port, cmu_stbd = afc.advance(0.02, 90_812.0, 282.21, 652.0, 1.0 / 120.0)
>>> history = np.empty((n_steps, len(SIGNAL_NAMES)))            # doctest: +SKIP
>>> afc.record(history[k])                                      # doctest: +SKIP

``advance(cmd_directional_cmu, p1_pa, t1_k, qbar_pa, dt_s) -> (cmu_port, cmu_stbd)``: the
command is the directional Cmu (positive rolls right: the port wing blows); ambient p1/T1
and qbar come from the flight model every step. After the call the attributes named in
:data:`SIGNAL_NAMES` (per-side Cmu command and output, directional output, tank and
plenum pressures, valve and slot openings, compressor state, flow, head temperature, slot
flows, overpressure count, cumulative masses, on-time and energy) hold the step's values;
``overpressure_times_s`` / ``overpressure_sides`` list the events.

Parameters: :class:`AfcParams` (frozen, keyword-only, validated: a bad value raises
``ValueError`` naming it). Operational knobs at its top level (``metering``,
``cut_in_psig``, ``compressor_failed``, ``initial_tank_psig``: 180 full, 0 empty);
hardware nested (:class:`CompressorParams`, :class:`HeadParams`, :class:`OrificeParams`).
Calibrated defaults are in :data:`CALIBRATION`; ``S_ref`` derives from
:data:`REFERENCE_QBAR_PA` (provisional), see :func:`reference_area_for`.

The equations as a pure function (tests, scipy cross-checks):
``state_derivatives(state: AfcState, inputs: AfcInputs, params) -> AfcState`` (same names).

Reports for the CLI (plain dicts): :func:`charge_report`, :func:`calibration_report`.
"""

from .constants import (
    CMU_MAX_TARGET,
    PSI_PA,
    REFERENCE_P1_PA,
    REFERENCE_QBAR_PA,
    REFERENCE_T1_K,
)
from .model import (
    STATE_NAMES,
    AfcInputs,
    AfcSignals,
    AfcState,
    idle_state,
    signals,
    state_derivatives,
)
from .params import (
    CALIBRATION,
    DEFAULT_S_REF_M2,
    AfcParams,
    Calibration,
    CompressorParams,
    HeadParams,
    Metering,
    OrificeParams,
    reference_area_for,
)
from .reports import calibration_report, charge_report
from .stepper import SIGNAL_NAMES, AfcStepper

__all__ = [
    "CALIBRATION",
    "CMU_MAX_TARGET",
    "DEFAULT_S_REF_M2",
    "PSI_PA",
    "REFERENCE_P1_PA",
    "REFERENCE_QBAR_PA",
    "REFERENCE_T1_K",
    "SIGNAL_NAMES",
    "STATE_NAMES",
    "AfcInputs",
    "AfcParams",
    "AfcSignals",
    "AfcState",
    "AfcStepper",
    "Calibration",
    "CompressorParams",
    "HeadParams",
    "Metering",
    "OrificeParams",
    "calibration_report",
    "charge_report",
    "idle_state",
    "reference_area_for",
    "signals",
    "state_derivatives",
]
