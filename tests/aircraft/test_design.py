"""The XML files say what the derivation in aircraft/design.py derives."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import aircraft
from aircraft import design

XML = aircraft.ROOT / "aircraft" / "afcuas" / "afcuas.xml"


def _functions() -> dict[str, ET.Element]:
    return {f.get("name"): f for f in ET.parse(XML).getroot().iter("function") if f.get("name")}


def _table(fn: ET.Element) -> np.ndarray:
    text = fn.find(".//tableData").text
    return np.array([[float(v) for v in ln.split()] for ln in text.strip().splitlines()])


def test_every_constant_coefficient_matches_the_derivation():
    funcs = _functions()
    for name, value in design.xml_coefficients(design.derive_aero()).items():
        constants = [float(v.text) for v in funcs[name].iter("value")]
        assert constants[-1] == pytest.approx(value, abs=6e-5), name


def test_lift_and_pitch_tables_match_the_derivation():
    a = design.derive_aero()
    funcs = _functions()
    np.testing.assert_allclose(
        _table(funcs["aero/force/lift_alpha"]), np.array(design.lift_table(a)), atol=6e-5
    )
    np.testing.assert_allclose(
        _table(funcs["aero/moment/pitch_alpha"]), np.array(design.pitch_table(a)), atol=6e-5
    )


def test_drag_polar_matches_the_derivation():
    a = design.derive_aero()
    constants = [float(v.text) for v in _functions()["aero/force/drag_basic"].iter("value")]
    assert constants == pytest.approx([a.CD0, a.induced_drag_factor], abs=6e-5)


def test_geometry_and_mass_in_the_xml():
    root = ET.parse(XML).getroot()
    g = design.Geometry()
    assert float(root.find("metrics/wingspan").text) == g.span_ft == 47.5
    assert float(root.find("metrics/chord").text) == g.chord_ft == 5.7
    assert float(root.find("metrics/wingarea").text) == pytest.approx(270.75)
    assert float(root.find("metrics/htailarea").text) == pytest.approx(g.htail_area_ft2, abs=0.01)
    assert float(root.find("metrics/vtailarea").text) == pytest.approx(g.vtail_area_ft2, abs=0.01)
    masses = {pm.get("name"): float(pm.find("weight").text) for pm in root.iter("pointmass")}
    afc = sum(w for n, w in masses.items() if n.startswith("AFC"))
    assert afc == pytest.approx(122.0)
    empty = float(root.find("mass_balance/emptywt").text)
    fuel = float(root.find("propulsion/tank/contents").text)
    assert empty + sum(masses.values()) + fuel == pytest.approx(1700.0)
    m = design.derive_mass()
    assert empty == pytest.approx(m.empty_weight_lbf)
    for axis in ("ixx", "iyy", "izz"):
        assert float(root.find(f"mass_balance/{axis}").text) == pytest.approx(
            getattr(m, f"{axis}_slug_ft2"), abs=0.1
        )


def test_point_masses_in_the_xml_are_the_derived_ones():
    root = ET.parse(XML).getroot()
    placed = {pm.get("name"): pm for pm in root.iter("pointmass")}
    for m in design.afc_point_masses():
        loc = placed[m.name].find("location")
        got = [float(loc.find(k).text) for k in "xyz"]
        assert got == pytest.approx([m.x_in, m.y_in, m.z_in], abs=0.01), m.name


def test_propeller_file_is_the_generated_one():
    text = (aircraft.ROOT / "engine" / "prop_afcuas_fp2.xml").read_text()
    assert text == design.propeller_xml()


def test_afc_lift_increment_table_is_the_section_curve():
    text = (aircraft.ROOT / "systems" / "afc_roll_channel.xml").read_text()
    block = text[text.index('name="fcs/afc/delta-cl-port"') :]
    rows = re.search(r"<tableData>(.*?)</tableData>", block, re.S).group(1)
    table = np.array([[float(v) for v in ln.split()] for ln in rows.strip().splitlines()])
    assert tuple(table[:, 0]) == design.AFC_SECTION_CMU_TABLE
    np.testing.assert_allclose(
        table[:, 1], [design.afc_section_delta_cl(c) for c in table[:, 0]], atol=6e-5
    )
    # Saturating lift augmentation: slope falls monotonically, value approaches the max.
    slopes = np.diff(table[:, 1]) / np.diff(table[:, 0])
    assert np.all(np.diff(slopes) < 0)
    assert table[-1, 1] == pytest.approx(design.AFC_SECTION_DCL_MAX, rel=1e-3)


def test_lift_slope_has_the_classical_limits():
    """Helmbold's slope tends to Prandtl's 2 pi A/(A + 2) for large A and to Jones's
    slender-wing pi A / 2 for small A (both with kappa = 1, M = 0)."""
    assert design.helmbold_lift_slope(40.0, 0.0, kappa=1.0) == pytest.approx(
        2 * math.pi * 40 / 42, rel=0.01
    )
    assert design.helmbold_lift_slope(0.05, 0.0, kappa=1.0) == pytest.approx(
        math.pi * 0.05 / 2, rel=0.01
    )


def test_strip_theory_roll_damping_by_numerical_integration():
    """Cl_p = -(2 c a / (S b^2)) * integral of y^2 over the span, p b / 2V = 1."""
    a = design.derive_aero()
    g = design.Geometry()
    y = np.linspace(-g.span_ft / 2, g.span_ft / 2, 20001)
    cl_p = -2 * g.chord_ft * a.a_wing / (g.wing_area_ft2 * g.span_ft**2) * np.trapezoid(y**2, y)
    assert a.Cl_p == pytest.approx(cl_p, rel=1e-6)


def test_propeller_reaches_rated_speed_region():
    c = design.propeller_coefficients()
    eff = c["J"] * c["C_T"] / np.where(c["C_P"] > 0, c["C_P"], np.nan)
    j_best = c["J"][np.nanargmax(eff)]
    assert 0.5 <= j_best <= 0.8
    assert np.nanmax(eff) == pytest.approx(0.8, abs=0.06)
