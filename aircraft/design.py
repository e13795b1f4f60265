"""Linear design-method derivation of the AFC UAS aerodynamic, mass and propeller data.

Every number written into ``aircraft/afcuas/afcuas.xml`` and the propeller file comes
from this module, so that a reader can re-run the derivation and a test can check that
the XML still matches it (``tests/aircraft/test_design.py``). The formulas, their
sources and the resulting numbers are explained in ``aircraft/afcuas/DERIVATION.md``.

Units follow JSBSim's aircraft files: feet, pounds, slugs, radians; coefficients are
per radian. Sources (all textbooks of the linear design method):

- [N]  R. C. Nelson, *Flight Stability and Automatic Control*, 2nd ed., 1998, ch. 2-3.
- [BM] R. W. Beard, T. W. McLain, *Small Unmanned Aircraft*, 2012, ch. 4 and app. E.
- [R]  D. P. Raymer, *Aircraft Design: A Conceptual Approach*, 5th ed., 2012, ch. 12
  (lift slope, drag build-up) and ch. 16.
- [Ro] J. Roskam, *Airplane Design* part V (radii of gyration) and part VI (DATCOM-based
  wing-body interference terms).
- [MC] B. W. McCormick, *Aerodynamics, Aeronautics and Flight Mechanics*, 2nd ed., 1995,
  ch. 6 (blade-element propeller theory with Prandtl tip loss).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

G0_FT_S2 = 32.174
"""Standard gravity [ft/s^2]."""

RHO_3000FT_SLUG_FT3 = 0.0021751
"""ISA density at 3000 ft [slug/ft^3] (U.S. Standard Atmosphere 1976)."""

A_3000FT_FT_S = 1105.3
"""ISA speed of sound at 3000 ft [ft/s]."""

MU_3000FT_SLUG_FT_S = 3.7010e-7
"""ISA dynamic viscosity at 3000 ft [slug/(ft s)]."""


@dataclass(frozen=True, kw_only=True)
class Geometry:
    """Planform and layout of the airframe (JSBSim structural frame: x aft, y right, z up).

    Lengths in [ft] unless the name says otherwise; angles in [deg].
    """

    span_ft: float = 47.5
    chord_ft: float = 5.7
    wing_le_x_in: float = 110.0
    wing_z_in: float = 24.0
    wing_incidence_deg: float = 1.5
    dihedral_deg: float = 6.0
    cg_fraction_mac: float = 0.28
    htail_arm_ft: float = 15.0
    htail_volume: float = 0.50
    htail_span_ft: float = 14.0
    htail_incidence_deg: float = 0.0
    vtail_arm_ft: float = 15.0
    vtail_volume: float = 0.035
    vtail_span_ft: float = 6.0
    vtail_centroid_height_ft: float = 3.0
    fuselage_length_ft: float = 27.5
    fuselage_width_ft: float = 3.0
    fuselage_side_area_ft2: float = 70.0
    elevator_area_ratio: float = 0.35
    rudder_area_ratio: float = 0.35
    afc_inboard_ft: float = 13.0
    afc_outboard_ft: float = 23.0

    @property
    def wing_area_ft2(self) -> float:
        """Rectangular wing reference area S [ft^2]."""
        return self.span_ft * self.chord_ft

    @property
    def aspect_ratio(self) -> float:
        """Wing aspect ratio b^2/S [-]."""
        return self.span_ft**2 / self.wing_area_ft2

    @property
    def htail_area_ft2(self) -> float:
        """Horizontal tail area from the tail volume, S_h = V_H S c / l_h [ft^2] ([N] eq. 2.21)."""
        return self.htail_volume * self.wing_area_ft2 * self.chord_ft / self.htail_arm_ft

    @property
    def vtail_area_ft2(self) -> float:
        """Vertical tail area from the tail volume, S_v = V_V S b / l_v [ft^2] ([N] eq. 2.68)."""
        return self.vtail_volume * self.wing_area_ft2 * self.span_ft / self.vtail_arm_ft

    @property
    def cg_x_in(self) -> float:
        """Design centre of gravity, also JSBSim's aerodynamic reference point [in]."""
        return self.wing_le_x_in + self.cg_fraction_mac * self.chord_ft * 12.0

    @property
    def afc_blown_area_ft2(self) -> float:
        """Planform area of one wing's blown section (slot span times chord) [ft^2]."""
        return (self.afc_outboard_ft - self.afc_inboard_ft) * self.chord_ft

    @property
    def afc_arm_ft(self) -> float:
        """Spanwise moment arm of each blown section's centroid [ft]."""
        return 0.5 * (self.afc_inboard_ft + self.afc_outboard_ft)


def helmbold_lift_slope(aspect_ratio: float, mach: float, kappa: float = 0.95) -> float:
    """Finite-wing lift-curve slope (Helmbold/DATCOM form, unswept) [1/rad].

    ``a = 2 pi A / (2 + sqrt(A^2 beta^2 / kappa^2 + 4))`` with ``beta^2 = 1 - M^2`` and
    ``kappa`` the airfoil's lift slope over 2 pi ([R] eq. 12.6).
    """
    beta2 = 1.0 - mach**2
    return 2.0 * math.pi * aspect_ratio / (2.0 + math.sqrt(aspect_ratio**2 * beta2 / kappa**2 + 4))


@dataclass(frozen=True, kw_only=True)
class Aero:
    """Aerodynamic coefficients of the linear model, per radian, about the design CG."""

    a_wing: float
    a_htail: float
    a_vtail: float
    downwash_gradient: float
    CL0: float
    CL_alpha: float
    CL_q: float
    CL_alphadot: float
    CL_de: float
    CL_max: float
    alpha_stall_rad: float
    Cm0: float
    Cm_alpha: float
    Cm_q: float
    Cm_alphadot: float
    Cm_de: float
    CD0: float
    induced_drag_factor: float
    CY_beta: float
    CY_r: float
    CY_dr: float
    Cl_beta: float
    Cl_p: float
    Cl_r: float
    Cl_dr: float
    Cn_beta: float
    Cn_p: float
    Cn_r: float
    Cn_dr: float
    cruise_CL: float
    terms: dict[str, float] = field(default_factory=dict)


def derive_aero(
    geo: Geometry = Geometry(), *, weight_lbf: float = 1700.0, cruise_tas_ft_s: float = 112.0
) -> Aero:
    """Derive the linear aerodynamic model from the geometry.

    Parameters
    ----------
    geo
        Airframe geometry.
    weight_lbf
        Weight used for the design cruise lift coefficient [lbf].
    cruise_tas_ft_s
        Design cruise true airspeed at 3000 ft used for Mach, Reynolds number and the
        lift coefficient in the rate derivatives that depend on it [ft/s].
    """
    S, b, c, A = geo.wing_area_ft2, geo.span_ft, geo.chord_ft, geo.aspect_ratio
    mach = cruise_tas_ft_s / A_3000FT_FT_S
    eta_h = eta_v = 0.9  # tail dynamic-pressure ratio, [N] sec. 2.3 typical value
    a_w = helmbold_lift_slope(A, mach)
    S_h, S_v = geo.htail_area_ft2, geo.vtail_area_ft2
    a_h = helmbold_lift_slope(geo.htail_span_ft**2 / S_h, mach)
    # The fuselage and horizontal tail end-plate the fin: effective AR = 1.55 geometric ([R] 16.4).
    a_v = helmbold_lift_slope(1.55 * geo.vtail_span_ft**2 / S_v, mach)
    deda = 2.0 * a_w / (math.pi * A)  # [N] eq. 2.23
    V_H, V_V = geo.htail_volume, geo.vtail_volume
    l_v, z_v = geo.vtail_arm_ft, geo.vtail_centroid_height_ft
    h_ac = 0.25
    dh = geo.cg_fraction_mac - h_ac

    # Lift: wing zero-lift angle of a 15 % cambered section (NACA 4415: -4 deg).
    alpha0L = math.radians(-4.0)
    i_w = math.radians(geo.wing_incidence_deg)
    i_t = math.radians(geo.htail_incidence_deg)
    CL0_w = a_w * (i_w - alpha0L)
    eps0 = deda * (i_w - alpha0L)
    tail_lift_ratio = eta_h * S_h / S * a_h
    CL0 = CL0_w + tail_lift_ratio * (i_t - eps0)
    CL_alpha = a_w + tail_lift_ratio * (1.0 - deda)  # [N] eq. 2.30
    tau_e = _flap_effectiveness(geo.elevator_area_ratio)
    tau_r = _flap_effectiveness(geo.rudder_area_ratio)
    CL_de = tail_lift_ratio * tau_e
    CL_q = 2.0 * eta_h * V_H * a_h  # [N] table 3.3
    CL_alphadot = CL_q * deda

    # Pitch: wing about the CG, tail, and the destabilising fuselage (Multhopp/Gilruth,
    # [N] eq. 2.33 with K_f = 0.012 for the quarter chord at 0.39 body length).
    Cm_ac = -0.09  # NACA 4415 section pitching moment about its aerodynamic centre
    Cm_alpha_fus = 0.012 * geo.fuselage_width_ft**2 * geo.fuselage_length_ft / (c * S) * 57.2958
    Cm0 = Cm_ac + CL0_w * dh + eta_h * V_H * a_h * (eps0 - i_t)
    Cm_alpha = a_w * dh - eta_h * V_H * a_h * (1.0 - deda) + Cm_alpha_fus  # [N] eq. 2.46
    Cm_de = -eta_h * V_H * a_h * tau_e
    Cm_q = -2.0 * eta_h * V_H * a_h * geo.htail_arm_ft / c  # [N] table 3.3 (tail only)
    Cm_alphadot = Cm_q * deda

    # Drag: component build-up ([R] sec. 12.5) at the design cruise Reynolds number.
    CD0, drag_terms = _drag_buildup(geo, cruise_tas_ft_s, mach)
    oswald = 0.75
    K = 1.0 / (math.pi * oswald * A)

    q = 0.5 * RHO_3000FT_SLUG_FT3 * cruise_tas_ft_s**2
    cruise_CL = weight_lbf / (q * S)

    # Side force and directional stability ([N] sec. 2.6, [Ro] VI).
    CY_beta_v = -eta_v * S_v / S * a_v
    # Body: -2 K_i S_0/S with the high-wing interference factor K_i = 1.5 (DATCOM 5.2.1.1).
    CY_beta_fus = -2.0 * 1.5 * (math.pi / 4 * geo.fuselage_width_ft**2) / S
    CY_beta = CY_beta_v + CY_beta_fus
    Cn_beta_v = eta_v * V_V * a_v
    # Body: -K_N K_Rl (S_fs/S)(l_f/b) per degree with K_N = 0.001, K_Rl = 1.0 ([N] eq. 2.73).
    Cn_beta_fus = (
        -0.001 * 1.0 * geo.fuselage_side_area_ft2 / S * geo.fuselage_length_ft / b * 57.2958
    )
    Cn_beta = Cn_beta_v + Cn_beta_fus

    # Roll: dihedral of a rectangular wing, fin height and high-wing interference.
    gamma = math.radians(geo.dihedral_deg)
    Cl_beta_dihedral = -a_w * gamma / 4.0  # strip theory, taper 1: -(a/6) G (1+2l)/(1+l)
    Cl_beta_fin = -(z_v / b) * eta_v * S_v / S * a_v
    z_wing_ft = 2.0  # wing above the fuselage centreline
    Cl_beta_highwing = -1.2 * math.sqrt(A) * (z_wing_ft / b) * (2.0 * geo.fuselage_width_ft / b)
    Cl_beta = Cl_beta_dihedral + Cl_beta_fin + Cl_beta_highwing

    # Rate derivatives: strip theory on the rectangular wing ([N] table 3.5, [BM] app. E).
    Cl_p = -a_w / 6.0
    Cl_r = cruise_CL / 4.0
    Cn_p = -cruise_CL / 8.0
    Cn_r_fin = -2.0 * eta_v * V_V * (l_v / b) * a_v
    Cn_r_wing = -CD0 / 4.0  # profile drag of the wing in yaw ([N] table 3.5)
    Cn_r = Cn_r_fin + Cn_r_wing
    CY_r = 2.0 * eta_v * S_v / S * (l_v / b) * a_v
    CY_dr = eta_v * S_v / S * a_v * tau_r
    Cn_dr = -eta_v * V_V * a_v * tau_r
    Cl_dr = (z_v / b) * CY_dr

    CL_max = 1.40  # NACA 4415 c_lmax 1.5 at Re 3-4 million, less 7 % for the finite wing
    alpha_stall = (CL_max - CL0) / CL_alpha

    terms = {
        "mach": mach,
        "tau_elevator": tau_e,
        "tau_rudder": tau_r,
        "CL0_wing": CL0_w,
        "epsilon0_rad": eps0,
        "Cm_alpha_fuselage": Cm_alpha_fus,
        "CY_beta_fin": CY_beta_v,
        "CY_beta_fuselage": CY_beta_fus,
        "Cn_beta_fin": Cn_beta_v,
        "Cn_beta_fuselage": Cn_beta_fus,
        "Cl_beta_dihedral": Cl_beta_dihedral,
        "Cl_beta_fin": Cl_beta_fin,
        "Cl_beta_highwing": Cl_beta_highwing,
        "Cn_r_fin": Cn_r_fin,
        "Cn_r_wing": Cn_r_wing,
        "oswald": oswald,
        **drag_terms,
    }
    return Aero(
        a_wing=a_w,
        a_htail=a_h,
        a_vtail=a_v,
        downwash_gradient=deda,
        CL0=CL0,
        CL_alpha=CL_alpha,
        CL_q=CL_q,
        CL_alphadot=CL_alphadot,
        CL_de=CL_de,
        CL_max=CL_max,
        alpha_stall_rad=alpha_stall,
        Cm0=Cm0,
        Cm_alpha=Cm_alpha,
        Cm_q=Cm_q,
        Cm_alphadot=Cm_alphadot,
        Cm_de=Cm_de,
        CD0=CD0,
        induced_drag_factor=K,
        CY_beta=CY_beta,
        CY_r=CY_r,
        CY_dr=CY_dr,
        Cl_beta=Cl_beta,
        Cl_p=Cl_p,
        Cl_r=Cl_r,
        Cl_dr=Cl_dr,
        Cn_beta=Cn_beta,
        Cn_p=Cn_p,
        Cn_r=Cn_r,
        Cn_dr=Cn_dr,
        cruise_CL=cruise_CL,
        terms=terms,
    )


def _flap_effectiveness(area_ratio: float) -> float:
    """Control-surface effectiveness tau from the flap-chord ratio.

    Thin-airfoil theory for a plain flap of chord ratio E ([MC] eq. 3.83):
    ``tau = 1 - (theta_f - sin theta_f)/pi`` with ``cos theta_f = 2E - 1``. For E = 0.35
    it gives 0.71; [N] fig. 2.21 (measured) reads about 0.55 there, the difference being
    viscous losses at the hinge gap, so the thin-airfoil value is multiplied by 0.8.
    """
    theta_f = math.acos(2.0 * area_ratio - 1.0)
    return 0.8 * (1.0 - (theta_f - math.sin(theta_f)) / math.pi)


def _drag_buildup(geo: Geometry, v_ft_s: float, mach: float) -> tuple[float, dict[str, float]]:
    """Parasite drag coefficient from a component build-up ([R] eqs. 12.24-12.32).

    Turbulent flat-plate skin friction ``Cf = 0.455/(log10 Re)^2.58``, Raymer's form
    factors, wetted areas from the geometry, fixed tricycle gear as 0.9 ft^2 of drag area,
    engine cooling as 0.8 ft^2 and 10 % for leakage and protuberances.
    """
    S = geo.wing_area_ft2

    def cf(length_ft: float) -> float:
        re = RHO_3000FT_SLUG_FT3 * v_ft_s * length_ft / MU_3000FT_SLUG_FT_S
        return 0.455 / math.log10(re) ** 2.58

    tc = 0.15
    ff_lifting = (1 + 0.6 / 0.3 * tc + 100 * tc**4) * 1.34 * mach**0.18
    wing = cf(geo.chord_ft) * ff_lifting * 2.04 * S / S
    tails = cf(3.7) * ff_lifting * 2.04 * (geo.htail_area_ft2 + geo.vtail_area_ft2) / S
    fineness = geo.fuselage_length_ft / geo.fuselage_width_ft
    ff_body = 1 + 60 / fineness**3 + fineness / 400
    body_wet = 0.8 * math.pi * geo.fuselage_width_ft * geo.fuselage_length_ft
    body = cf(geo.fuselage_length_ft) * ff_body * body_wet / S
    gear = 0.9 / S
    cooling = 0.8 / S
    total = 1.10 * (wing + tails + body + gear + cooling)
    return total, {
        "CD0_wing": wing,
        "CD0_tails": tails,
        "CD0_fuselage": body,
        "CD0_gear": gear,
        "CD0_cooling": cooling,
    }


AFC_SECTION_DCL_MAX = 2.0
"""Saturated lift increment of a blown section [-] (Coanda trailing-edge slot, no flap)."""

AFC_SECTION_DCL_SLOPE = 60.0
"""Initial lift augmentation dCl/dCmu of a blown section [-] (separation-control regime)."""


def afc_section_delta_cl(cmu_section: float) -> float:
    """Circulation-control lift increment of a blown section [-].

    ``dCl = dCl_max tanh(k Cmu / dCl_max)`` with k = 60 and dCl_max = 2.0, Cmu referred to
    the section's own planform area. The shape follows published circulation-control data
    (R. J. Englar, AIAA 2000-2541: augmentation dCl/dCmu of order 40-80 at low Cmu in the
    separation-control regime, then a falling slope and saturation); it is representative,
    not a fit to one data set.
    """
    return AFC_SECTION_DCL_MAX * math.tanh(
        AFC_SECTION_DCL_SLOPE * max(cmu_section, 0.0) / AFC_SECTION_DCL_MAX
    )


AFC_SECTION_CMU_TABLE = (0.0, 0.001, 0.0025, 0.005, 0.01, 0.02, 0.03, 0.05, 0.08, 0.15)
"""Breakpoints of the lift-increment table written into ``systems/afc_roll_channel.xml``."""


def lift_table(aero: Aero) -> tuple[tuple[float, float], ...]:
    """CL(alpha) of the whole aircraft at zero elevator: linear to the stall, then a
    rounded peak at CL_max and the separated-flow plateau of a thick cambered section."""

    def lin(alpha: float) -> float:
        return aero.CL0 + aero.CL_alpha * alpha

    a_s = aero.alpha_stall_rad
    return (
        (-0.50, -0.45),
        (-0.30, -0.70),
        (-0.22, -0.70),
        (-0.15, lin(-0.15)),
        (0.0, lin(0.0)),
        (0.15, lin(0.15)),
        (a_s - 0.02, lin(a_s - 0.02) - 0.02),
        (a_s + 0.01, aero.CL_max),
        (a_s + 0.045, aero.CL_max - 0.10),
        (a_s + 0.095, aero.CL_max - 0.25),
        (0.40, 1.00),
        (0.60, 0.85),
        (0.90, 0.50),
    )


def pitch_table(aero: Aero) -> tuple[tuple[float, float], ...]:
    """Cm(alpha) at zero elevator: linear within +/-0.3 rad, held constant beyond."""

    def lin(alpha: float) -> float:
        return aero.Cm0 + aero.Cm_alpha * alpha

    return (
        (-0.40, lin(-0.30)),
        (-0.30, lin(-0.30)),
        (0.0, lin(0.0)),
        (0.30, lin(0.30)),
        (0.40, lin(0.30)),
    )


def xml_coefficients(aero: Aero) -> dict[str, float]:
    """The constant of each named aerodynamic function of ``afcuas.xml`` (per radian)."""
    return {
        "aero/force/lift_elevator": aero.CL_de,
        "aero/force/lift_pitch_rate": aero.CL_q,
        "aero/force/lift_alphadot": aero.CL_alphadot,
        "aero/force/side_beta": aero.CY_beta,
        "aero/force/side_yaw_rate": aero.CY_r,
        "aero/force/side_rudder": aero.CY_dr,
        "aero/moment/roll_beta": aero.Cl_beta,
        "aero/moment/roll_damping": aero.Cl_p,
        "aero/moment/roll_yaw_rate": aero.Cl_r,
        "aero/moment/roll_rudder": aero.Cl_dr,
        "aero/moment/pitch_elevator": aero.Cm_de,
        "aero/moment/pitch_damping": aero.Cm_q,
        "aero/moment/pitch_alphadot": aero.Cm_alphadot,
        "aero/moment/yaw_beta": aero.Cn_beta,
        "aero/moment/yaw_roll_rate": aero.Cn_p,
        "aero/moment/yaw_damping": aero.Cn_r,
        "aero/moment/yaw_rudder": aero.Cn_dr,
    }


@dataclass(frozen=True, kw_only=True)
class PointMass:
    """A point mass in JSBSim's structural frame."""

    name: str
    weight_lbf: float
    x_in: float
    y_in: float
    z_in: float


def afc_point_masses(geo: Geometry = Geometry()) -> tuple[PointMass, ...]:
    """The 122 lb of AFC hardware where it sits (airframe spec).

    Compressor and power supply (95 lb) in the fuselage just behind the wing, the 2.0 ft^3
    tank (10 lb) under the wing at the CG, ducting (7 lb) split along each wing to the mid
    blown span, and the plenums (10 lb) in the outboard wing at the blown sections' centroid.
    """
    x_duct = geo.wing_le_x_in + 0.5 * geo.chord_ft * 12
    x_plenum = geo.wing_le_x_in + 0.80 * geo.chord_ft * 12
    y_mid = geo.afc_arm_ft * 12 * 0.5
    y_plenum = geo.afc_arm_ft * 12
    return (
        PointMass(
            name="AFC compressor and power supply",
            weight_lbf=95.0,
            x_in=geo.cg_x_in + 40.0,
            y_in=0.0,
            z_in=-4.0,
        ),
        PointMass(name="AFC supply tank", weight_lbf=10.0, x_in=geo.cg_x_in, y_in=0.0, z_in=0.0),
        PointMass(
            name="AFC ducting port", weight_lbf=3.5, x_in=x_duct, y_in=-y_mid, z_in=geo.wing_z_in
        ),
        PointMass(
            name="AFC ducting starboard",
            weight_lbf=3.5,
            x_in=x_duct,
            y_in=y_mid,
            z_in=geo.wing_z_in,
        ),
        PointMass(
            name="AFC plenum port",
            weight_lbf=5.0,
            x_in=x_plenum,
            y_in=-y_plenum,
            z_in=geo.wing_z_in,
        ),
        PointMass(
            name="AFC plenum starboard",
            weight_lbf=5.0,
            x_in=x_plenum,
            y_in=y_plenum,
            z_in=geo.wing_z_in,
        ),
    )


@dataclass(frozen=True, kw_only=True)
class MassModel:
    """Empty airframe mass properties that, with the point masses and fuel, make 1700 lbf."""

    empty_weight_lbf: float
    empty_cg_x_in: float
    fuel_lbf: float
    payload_lbf: float
    ixx_slug_ft2: float
    iyy_slug_ft2: float
    izz_slug_ft2: float
    total_ixx_slug_ft2: float
    total_iyy_slug_ft2: float
    total_izz_slug_ft2: float


def derive_mass(
    geo: Geometry = Geometry(),
    *,
    mtow_lbf: float = 1700.0,
    fuel_lbf: float = 120.0,
    payload_lbf: float = 60.0,
    payload_x_in: float = 60.0,
) -> MassModel:
    """Empty weight, its CG and inertia so that the loaded aircraft matches the design.

    Total inertia from Roskam's non-dimensional radii of gyration for single-engine
    propeller aircraft ([Ro] V table 10.1: R_x = 0.25, R_y = 0.38, R_z = 0.39),
    ``I = W (k R)^2 / (4 g)`` with k = b, L and (b+L)/2. JSBSim adds the point masses'
    own contributions about the CG, so they are subtracted from the empty values here.
    The empty CG is placed so that the loaded CG is the design CG (fuel tank at the CG).
    """
    masses = afc_point_masses(geo)
    payload = PointMass(
        name="payload", weight_lbf=payload_lbf, x_in=payload_x_in, y_in=0.0, z_in=-6.0
    )
    movable = (*masses, payload)
    w_points = sum(m.weight_lbf for m in movable)
    empty = mtow_lbf - fuel_lbf - w_points
    xcg = geo.cg_x_in
    empty_cg = (
        mtow_lbf * xcg - fuel_lbf * xcg - sum(m.weight_lbf * m.x_in for m in movable)
    ) / empty
    b, L = geo.span_ft, geo.fuselage_length_ft
    ixx = mtow_lbf * (0.25 * b) ** 2 / (4 * G0_FT_S2)
    iyy = mtow_lbf * (0.38 * L) ** 2 / (4 * G0_FT_S2)
    izz = mtow_lbf * (0.39 * (b + L) / 2) ** 2 / (4 * G0_FT_S2)

    def point_inertia(axes: str) -> float:
        total = 0.0
        for m in movable:
            dx = (m.x_in - xcg) / 12
            dy = m.y_in / 12
            dz = m.z_in / 12
            r2 = {"x": dy**2 + dz**2, "y": dx**2 + dz**2, "z": dx**2 + dy**2}[axes]
            total += m.weight_lbf / G0_FT_S2 * r2
        # The empty mass sits away from the loaded CG too: parallel-axis term of its offset.
        dxe = (empty_cg - xcg) / 12
        total += empty / G0_FT_S2 * {"x": 0.0, "y": dxe**2, "z": dxe**2}[axes]
        return total

    return MassModel(
        empty_weight_lbf=empty,
        empty_cg_x_in=empty_cg,
        fuel_lbf=fuel_lbf,
        payload_lbf=payload_lbf,
        ixx_slug_ft2=ixx - point_inertia("x"),
        iyy_slug_ft2=iyy - point_inertia("y"),
        izz_slug_ft2=izz - point_inertia("z"),
        total_ixx_slug_ft2=ixx,
        total_iyy_slug_ft2=iyy,
        total_izz_slug_ft2=izz,
    )


@dataclass(frozen=True, kw_only=True)
class Propeller:
    """A fixed-pitch two-blade propeller analysed by blade-element momentum theory."""

    diameter_in: float = 70.0
    blades: int = 2
    pitch_in: float = 44.0
    root_chord_ratio: float = 0.10
    tip_chord_ratio: float = 0.06
    hub_ratio: float = 0.15


def propeller_coefficients(
    prop: Propeller = Propeller(), advance_ratios: np.ndarray | None = None
) -> dict[str, np.ndarray]:
    """Thrust and power coefficients C_T(J), C_P(J) by blade-element momentum theory.

    At each of 40 radial stations the axial induced velocity ``w`` balances the blade-element
    thrust with the momentum thrust of the annulus, ``dT = 4 pi r rho F (V + w) w dr``, with
    Prandtl's tip-loss factor F ([MC] sec. 6.5); swirl is neglected (light disc loading).
    The balance is monotonic in ``w`` and solved by bisection, which also covers the static
    case. The section is a Clark-Y-like airfoil: ``c_l = 5.7 (alpha - alpha_0)`` with
    alpha_0 = -4 deg, capped at +1.2/-0.6 (stalled), ``c_d = 0.012 + 0.012 c_l^2``.
    Geometric pitch is constant (a helicoidal blade) and the chord tapers linearly.
    Coefficients are JSBSim's: ``C_T = T/(rho n^2 D^4)``, ``C_P = P/(rho n^3 D^5)``,
    ``J = V/(n D)``.
    """
    if advance_ratios is None:
        advance_ratios = np.round(np.arange(0.0, 1.45, 0.1), 2)
    # Non-dimensional units: rho = 1, n = 1, D = 1 (R = 0.5), so V = J and Omega r = 2 pi r.
    radius = 0.5
    r = np.linspace(prop.hub_ratio, 0.995, 40) * radius
    dr = np.full_like(r, (0.995 - prop.hub_ratio) * radius / 39)
    x = r / radius
    chord = (
        (
            prop.root_chord_ratio
            + (prop.tip_chord_ratio - prop.root_chord_ratio)
            * (x - prop.hub_ratio)
            / (1 - prop.hub_ratio)
        )
        * 2
        * radius
    )
    pitch = prop.pitch_in / prop.diameter_in
    beta = np.arctan(pitch / (2 * math.pi * r))
    alpha0 = math.radians(-4.0)
    blades = prop.blades
    vt = 2 * math.pi * r

    def element(w: np.ndarray, v: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        va = v + w
        phi = np.arctan2(va, vt)
        cl = np.clip(5.7 * (beta - phi - alpha0), -0.6, 1.2)
        cd = 0.012 + 0.012 * cl**2
        w2 = va**2 + vt**2
        dT = 0.5 * blades * w2 * chord * (cl * np.cos(phi) - cd * np.sin(phi)) * dr
        dQ = 0.5 * blades * w2 * chord * (cl * np.sin(phi) + cd * np.cos(phi)) * r * dr
        return dT, dQ, phi

    cts, cps = [], []
    for J in advance_ratios:
        v = float(J)
        lo = np.full_like(r, -0.45 * v)
        hi = np.full_like(r, 2.0 + v)
        for _ in range(60):
            w = 0.5 * (lo + hi)
            dT, _, phi = element(w, v)
            f_tip = blades / 2 * (radius - r) / (r * np.maximum(np.sin(phi), 1e-3))
            F = 2 / math.pi * np.arccos(np.clip(np.exp(-f_tip), 0.0, 1.0))
            residual = dT - 4 * math.pi * r * F * (v + w) * w * dr
            lo = np.where(residual > 0, w, lo)
            hi = np.where(residual > 0, hi, w)
        dT, dQ, _ = element(0.5 * (lo + hi), v)
        cts.append(float(np.sum(dT)))
        cps.append(float(np.sum(dQ)) * 2 * math.pi)
    return {
        "J": np.asarray(advance_ratios, dtype=float),
        "C_T": np.asarray(cts),
        "C_P": np.asarray(cps),
    }


def propeller_xml(prop: Propeller = Propeller(), *, ixx_slug_ft2: float = 1.5) -> str:
    """The JSBSim propeller file for ``prop`` (tables from :func:`propeller_coefficients`)."""
    coeffs = propeller_coefficients(prop)
    rows_t = "\n".join(
        f"      {j:4.2f}  {ct: .4f}" for j, ct in zip(coeffs["J"], coeffs["C_T"], strict=True)
    )
    rows_p = "\n".join(
        f"      {j:4.2f}  {cp: .4f}" for j, cp in zip(coeffs["J"], coeffs["C_P"], strict=True)
    )
    return f"""<?xml version="1.0"?>
<!--
  Fixed-pitch two-blade propeller of the AFC UAS, {prop.diameter_in:.0f} in diameter,
  {prop.pitch_in:.0f} in geometric pitch. Generated by aircraft/design.py (propeller_xml):
  blade-element momentum theory with Prandtl tip loss; see aircraft/afcuas/DERIVATION.md.
  Sized so that the O-200 reaches close to its rated 2750 rpm at full throttle in level
  cruise at 3000 ft.
-->
<propeller name="AFC UAS fixed-pitch {prop.diameter_in:.0f}x{prop.pitch_in:.0f}">
  <ixx unit="SLUG*FT2"> {ixx_slug_ft2:.2f} </ixx>
  <diameter unit="IN"> {prop.diameter_in:.1f} </diameter>
  <numblades> {prop.blades} </numblades>
  <table name="C_THRUST" type="internal">
    <tableData>
{rows_t}
    </tableData>
  </table>
  <table name="C_POWER" type="internal">
    <tableData>
{rows_p}
    </tableData>
  </table>
</propeller>
"""


if __name__ == "__main__":  # pragma: no cover - maintenance entry point
    import sys

    if sys.argv[1:] == ["--write-propeller"]:
        from pathlib import Path

        target = Path(__file__).parent / "engine" / "prop_afcuas_fp2.xml"
        target.write_text(propeller_xml())
        print(f"wrote {target.name}")
    else:
        print(derive_aero())
        print(derive_mass())
