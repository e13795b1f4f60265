"""Calibration at the reference flight condition (spec's targets), and its qbar scaling.

If REFERENCE_QBAR_PA is updated to the airframe's trimmed qbar, this file is the check to
re-run: S_ref re-derives from it and every target below must still hold.
"""

from __future__ import annotations

import dataclasses
import json

import pytest

from systems.afc import (
    CALIBRATION,
    CMU_MAX_TARGET,
    REFERENCE_QBAR_PA,
    AfcParams,
    reference_area_for,
)
from systems.afc.reports import calibration_report


@pytest.fixture(scope="module")
def report() -> dict:
    return calibration_report()


def test_report_is_plain_json(report: dict) -> None:
    assert json.loads(json.dumps(report)) == report
    assert report["qbar_pa"] == REFERENCE_QBAR_PA


def test_max_cmu_is_about_0_05(report: dict) -> None:
    assert report["cmu_max"] == pytest.approx(0.05, rel=0.10)


def test_compressor_alone_sustains_about_0_0075(report: dict) -> None:
    assert report["cmu_compressor_sustained"] == pytest.approx(0.0075, rel=0.20)


@pytest.mark.parametrize("metering", ["SVM", "EAM", "VAM"])
def test_full_tank_holds_max_roll_for_tens_of_seconds(report: dict, metering: str) -> None:
    hold = report["max_roll_hold_s"][metering]
    assert hold is not None
    assert hold >= 20.0
    assert report["max_roll_rise_s"][metering] < 0.5


def test_overpressure_only_where_the_metering_implies_it(report: dict) -> None:
    # EAM's fixed-open supply valve puts tank pressure on both plenums; SVM and VAM meter it.
    assert report["max_roll_overpressure_count"]["SVM"] == 0
    assert report["max_roll_overpressure_count"]["VAM"] == 0
    assert report["max_roll_overpressure_count"]["EAM"] >= 2


@pytest.mark.parametrize("qbar", [900.0, 2500.0])
def test_updating_the_reference_qbar_keeps_the_targets(qbar: float) -> None:
    s_ref = reference_area_for(qbar, CALIBRATION.slot_cd * CALIBRATION.slot_area_m2)
    params = dataclasses.replace(AfcParams(), s_ref_m2=s_ref)
    rep = calibration_report(qbar_pa=qbar, params=params)
    assert rep["cmu_max"] == pytest.approx(CMU_MAX_TARGET, rel=0.02)
    assert rep["cmu_compressor_sustained"] == pytest.approx(0.0075, rel=0.20)
