"""Fast fixed-step integrator of the AFC system, advanced by the bridge at JSBSim's dt.

Numerical scheme
----------------
The wing plenums are stiff against dt = 1/120 s: the Cmu loop closes algebraically through
the slot opening (closed-loop time constants of a few ms), a plenum fed through a wide-open
valve equalises with the tank in well under a millisecond, and the SVM loop through the
plenum rings at ~50 rad/s. Backward Euler would be stable but its transients are wrong by
tens of per cent at this dt; explicit schemes are unstable. The scheme used is therefore:

* **Each wing: an exponential Rosenbrock-Euler step** (Hochbruck, Ostermann & Schweitzer,
  SIAM J. Numer. Anal. 47 (2009) 786) on the 2-state block (plenum pressure, opening of the
  actuator in the Cmu loop): x1 = x0 + h phi1(hJ) F(x0), phi1(z) = (e^z - 1)/z, evaluated in
  closed form for the 2x2 Jacobian from its eigenvalues. It is exact for linear
  constant-coefficient dynamics however stiff, second order otherwise, and never amplifies a
  decaying mode. The other actuator of the wing (SVM slot, EAM valve: fixed targets; VAM
  valve: the pressure loop) follows its own exact exponential lag, the VAM one with a
  target varying linearly over the step (predictor-corrector on the plenum pressure).
* **Adaptive halving**: the nonlinear remainder R = F(x1) - F(x0) - J (x1 - x0), filtered
  by the same phi1 (so a damped stiff mode does not raise a false alarm), estimates the
  local error h/2 phi1(hJ) R. Where it exceeds 1e-4 of the pressure or 1e-3 of the
  opening (a saturation switching, a plenum filling from ambient), the step is halved
  recursively (at most 2^6 pieces); where the slot loop leaves saturation inside a step
  the split is placed at the computed exit time instead (the saturated opening is an exact
  exponential). In steady flight no step is split.
* **Idle wing** (zero command, its Cmu-loop opening decayed below 1e-9 and closed): the
  plenum equation is scalar; it is solved exactly where it is linear (choked drain or feed,
  within 1e-4 of equalising) and by the scalar exponential step, with the same error
  check, elsewhere.
* **Tank, compressor, head**: explicit (their time constants are tens of seconds to
  minutes); the head follows the exact exponential of its RC network over the step.
* **Conservation**: air masses are the state. Each orifice's mass over the step is the
  integral of its linearised flow along the same exponential trajectory (through
  phi2(hJ)), then corrected, in proportion to the orifices' conductances, so that valve-in
  minus slot-out equals the plenum's mass change exactly; the tank loses exactly what the
  valves pass. The audit "tank + plenums = initial + compressor in - slots out" therefore
  holds to rounding.

All arithmetic is on Python floats with ``math`` (numpy scalar operations cost about a
microsecond each); constants, including exp(-dt/tau), are cached per dt.
"""

from __future__ import annotations

import math
from collections.abc import Callable, MutableSequence

from .constants import GAMMA, JET_COEFF, PR_CRITICAL, PSI_CHOKED, PSI_PA, R_AIR
from .model import AfcState, idle_state
from .params import AfcParams, Metering
from .physics import band_coefficients

_INV_G = 1.0 / GAMMA
_INV_G1 = 1.0 + 1.0 / GAMMA
_EXPJ = (GAMMA - 1.0) / GAMMA

_TOL_P = 1.0e-4
"""Local error tolerance on a plenum pressure, relative [-]."""
_TOL_U = 1.0e-3
"""Local error tolerance on an opening [-]."""
_MAX_DEPTH = 6
"""At most 2**6 pieces per step."""
_U_SNAP = 1.0e-9
"""A commandless wing's decaying Cmu-loop opening is closed below this [-]."""
_SAT_MARGIN = 0.002
"""Just outside saturation the Jacobian keeps the loop's feedback (see make_wing_kernel)."""
_SAT_HI = 1.0 + _SAT_MARGIN
_SAT_LO = -_SAT_MARGIN
_Z_MAX = 50.0
_LIN = 1.0e-4
"""Relative pressure difference below which an equalising orifice is treated as linear."""
"""Overflow guard on h*lambda (a growing mode this fast would be split long before)."""

SIGNAL_NAMES: tuple[str, ...] = (
    "time_s",
    "cmd_directional_cmu",
    "cmd_cmu_port",
    "cmd_cmu_stbd",
    "cmu_port",
    "cmu_stbd",
    "cmu_directional",
    "p1_pa",
    "p_tank_pa",
    "p_plenum_port_pa",
    "p_plenum_stbd_pa",
    "u_valve_port",
    "u_valve_stbd",
    "u_slot_port",
    "u_slot_stbd",
    "compressor_on",
    "mdot_compressor_kg_s",
    "t_head_k",
    "mdot_slot_port_kg_s",
    "mdot_slot_stbd_kg_s",
    "overpressure_count",
    "m_air_kg",
    "m_compressor_in_kg",
    "m_slot_out_kg",
    "m_relief_vented_kg",
    "compressor_on_time_s",
    "compressor_energy_j",
)
"""Names (with units) of :meth:`AfcStepper.signal_values`, in order."""


def _phi12(z: float) -> tuple[float, float]:
    # phi1(z) = (e^z - 1)/z and phi2(z) = (e^z - 1 - z)/z^2 = (phi1 - 1)/z, by series near 0.
    if z > _Z_MAX:
        z = _Z_MAX
    if -1.0e-3 < z < 1.0e-3:
        return 1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)), 0.5 + z * (1.0 / 6.0 + z / 24.0)
    f1 = math.expm1(z) / z
    return f1, (f1 - 1.0) / z


def phi_coefficients(
    m00: float, m01: float, m10: float, m11: float
) -> tuple[float, float, float, float]:
    """(a1, b1, a2, b2) with phi1(M) = a1 I + b1 M and phi2(M) = a2 I + b2 M, M real 2x2.

    By Cayley-Hamilton an analytic function of a 2x2 matrix is a I + b M, with b the divided
    difference of the function over the two eigenvalues (its derivative when they coincide;
    Im f(lambda)/Im(lambda) for a complex pair). The small eigenvalue of a real pair is
    det/lambda_big, free of cancellation.
    """
    half = 0.5 * (m00 + m11)
    det = m00 * m11 - m01 * m10
    disc = half * half - det
    if disc > 1.0e-12:
        s = math.sqrt(disc)
        lb = half - s if half < 0.0 else half + s
        ls = det / lb
        # phi1, phi2 of both eigenvalues (inline _phi12: this is the hot path)
        z = lb if lb < _Z_MAX else _Z_MAX
        if -1.0e-3 < z < 1.0e-3:
            g1 = 0.5 + z * (1.0 / 6.0 + z / 24.0)
            f1 = 1.0 + z * g1
        else:
            f1 = math.expm1(z) / z
            g1 = (f1 - 1.0) / z
        z = ls if ls < _Z_MAX else _Z_MAX
        if -1.0e-3 < z < 1.0e-3:
            g2 = 0.5 + z * (1.0 / 6.0 + z / 24.0)
            f2 = 1.0 + z * g2
        else:
            f2 = math.expm1(z) / z
            g2 = (f2 - 1.0) / z
        d = lb - ls
        b1 = (f1 - f2) / d
        b2 = (g1 - g2) / d
        return f1 - b1 * lb, b1, g1 - b2 * lb, b2
    if disc < -1.0e-12:
        s = math.sqrt(-disc)
        x = half if half < _Z_MAX else _Z_MAX
        den = x * x - disc  # |z|^2
        if den < 1.0e-6:
            zc = complex(x, s)
            gc = 0.5 + zc * (1.0 / 6.0 + zc / 24.0)
            fc = 1.0 + zc * gc
            fr, fi, gr, gi = fc.real, fc.imag, gc.real, gc.imag
        else:
            # f = (e^z - 1)/z and g = (f - 1)/z for z = x + i s, in real arithmetic.
            ex = math.exp(x)
            cr = ex * math.cos(s) - 1.0
            ci = ex * math.sin(s)
            fr = (cr * x + ci * s) / den
            fi = (ci * x - cr * s) / den
            cr = fr - 1.0
            gr = (cr * x + fi * s) / den
            gi = (fi * x - cr * s) / den
        b1 = fi / s
        b2 = gi / s
        return fr - b1 * x, b1, gr - b2 * x, b2
    # Confluent eigenvalue: the derivatives phi1' = phi2 + ..., from the series or
    # phi1' = (e^z - phi1)/z, phi2' = (phi1' - phi2)/z.
    f, g = _phi12(half)
    if -1.0e-3 < half < 1.0e-3:
        df = 0.5 + half * (1.0 / 3.0 + half / 8.0)
        dg = 1.0 / 6.0 + half / 12.0
    else:
        df = (math.exp(min(half, _Z_MAX)) - f) / half
        dg = (df - g) / half
    return f - df * half, df, g - dg * half, dg


Kernel = Callable[..., tuple[float, float, float, float, float, float, float]]


def make_wing_kernel(params: AfcParams) -> Kernel:
    """Build the one-wing step function for ``params`` (constants bound in a closure).

    The returned function ``kernel(m0, uc0, uo0, cmd, p_t, p1, rt, kv, ks, iqs, h, eo, fo)``
    advances one wing by ``h`` with the tank pressure ``p_t``, ambient ``p1``, R T1 ``rt``,
    ``kv`` = Cd_v A_v / sqrt(R T1), ``ks`` = Cd_s A_s / sqrt(R T1) and ``iqs`` =
    1/(qbar S_ref) frozen, where ``uc`` is the opening in the Cmu loop (SVM: supply valve;
    EAM, VAM: slot) and ``uo`` the other one, whose lag factor is ``eo`` = exp(-h/tau_o) and
    ``fo`` = (1 - eo) tau_o / h. It returns
    ``(m1, uc1, uo1, valve_mass, slot_mass, cmu1, p_plenum1)``.

    The orifice law (physics.orifice_flux) is written out inline here: this is the hot path,
    and a call per orifice would cost as much as the arithmetic.
    """
    svm = params.metering is Metering.SVM
    vam = params.metering is Metering.VAM
    vol = params.plenum_volume_m3
    band = params.orifice_band
    c1, c3 = band_coefficients(band)
    c3x3 = 3.0 * c3
    if svm:
        kc = params.svm_valve_gain_per_cmu
        inv_tc = 1.0 / params.valve_lag_s
    else:
        kc = (
            params.eam_slot_gain_per_cmu
            if params.metering is Metering.EAM
            else params.vam_slot_gain_per_cmu
        )
        inv_tc = 1.0 / params.slot_lag_s
    kpv = params.vam_valve_gain_per_pa
    pset_g = params.vam_setpoint_psig * PSI_PA
    prc, psic, jet, ig, expj = PR_CRITICAL, PSI_CHOKED, JET_COEFF, _INV_G, _EXPJ
    jet_ig2, jet_ig1 = 2.0 * JET_COEFF * _INV_G, JET_COEFF * _INV_G1
    sqrt, expm1, exp = math.sqrt, math.expm1, math.exp
    phi = phi_coefficients

    def orifice(pu: float, pd: float, k: float) -> tuple[float, float, float]:
        # Flow k pu psi(pd/pu) for pu >= pd, with d/d(pd) and d/d(pu).
        pr = pd / pu
        if pr <= prc:
            return k * pu * psic, 0.0, k * psic
        d = 1.0 - pr
        if d < band:
            d2 = d * d
            psi = (c1 + c3 * d2) * d
            dpsi = -(c1 + c3x3 * d2)
        else:
            a = pr**ig
            psi = sqrt(jet * a * (a - pr))
            dpsi = (jet_ig2 * a * a / pr - jet_ig1 * a) / (2.0 * psi)
        return k * pu * psi, k * dpsi, k * (psi - pr * dpsi)

    def ev(p, uc, uo, c, pt, p1, rt, kv, ks, iqs, rv):
        # Block right-hand side F = (dp/dt, duc/dt), its Jacobian (a b; dd e), the raw P
        # output r, the full-open valve flow gv, slot flow gs, Cmu per slot opening kap, and
        # the full-open conductances dgv, dgs (d flow / d p_plenum), and the loop's regime
        # (+1/-1 saturated open/shut, 0 proportional; the Jacobian keeps the feedback in a
        # small margin outside saturation, where the loop is about to take over).
        # The forward branches (tank -> plenum -> ambient) are orifice() written out: they
        # run twice per wing and step; the reverse ones are rare and call it.
        if pt >= p:
            pr = p / pt
            if pr <= prc:
                gv, dgv = kv * pt * psic, 0.0
            else:
                d = 1.0 - pr
                if d < band:
                    d2 = d * d
                    gv, dgv = kv * pt * (c1 + c3 * d2) * d, -kv * (c1 + c3x3 * d2)
                else:
                    a = pr**ig
                    psi = sqrt(jet * a * (a - pr))
                    gv, dgv = kv * pt * psi, kv * (jet_ig2 * a * a / pr - jet_ig1 * a) / (2.0 * psi)
        else:
            gv, _, dgv = orifice(p, pt, kv)
            gv, dgv = -gv, -dgv
        if p > p1:
            pr = p1 / p
            if pr <= prc:
                gs, dgs = ks * p * psic, ks * psic
            else:
                d = 1.0 - pr
                if d < band:
                    d2 = d * d
                    psi = (c1 + c3 * d2) * d
                    dpsi = -(c1 + c3x3 * d2)
                else:
                    a = pr**ig
                    psi = sqrt(jet * a * (a - pr))
                    dpsi = (jet_ig2 * a * a / pr - jet_ig1 * a) / (2.0 * psi)
                gs, dgs = ks * p * psi, ks * (psi - pr * dpsi)
            x = pr**expj
            vj = sqrt(jet * rt * (1.0 - x)) if x < 1.0 else 0.0
            kap = gs * vj * iqs
        else:
            gs, dgs, _ = orifice(p1, p, ks)
            gs, vj, kap = -gs, 0.0, 0.0
        if svm:
            r = kc * (c - uo * kap)
            dp = rv * (uc * gv - uo * gs)
            a = rv * (uc * dgv - uo * dgs)
            b = rv * gv
            if r >= _SAT_HI:
                du, dd, e, reg = (1.0 - uc) * inv_tc, 0.0, -inv_tc, 1
            elif r <= (_SAT_LO if c > 0.0 else 0.0):
                du, dd, e, reg = -uc * inv_tc, 0.0, -inv_tc, -1
            else:
                dkap = (dgs * vj + gs * rt * x / (p * vj)) * iqs if vj > 0.0 else 0.0
                tg = 0.0 if r < 0.0 else (1.0 if r > 1.0 else r)
                du, dd, e, reg = (tg - uc) * inv_tc, -kc * uo * dkap * inv_tc, -inv_tc, 0
        else:
            r = kc * (c - uc * kap)
            dp = rv * (uo * gv - uc * gs)
            a = rv * (uo * dgv - uc * dgs)
            b = -rv * gs
            if r >= _SAT_HI:
                du, dd, e, reg = (1.0 - uc) * inv_tc, 0.0, -inv_tc, 1
            elif r <= (_SAT_LO if c > 0.0 else 0.0):
                du, dd, e, reg = -uc * inv_tc, 0.0, -inv_tc, -1
            else:
                dkap = (dgs * vj + gs * rt * x / (p * vj)) * iqs if vj > 0.0 else 0.0
                tg = 0.0 if r < 0.0 else (1.0 if r > 1.0 else r)
                e = -(1.0 + kc * kap) * inv_tc
                du, dd, reg = (tg - uc) * inv_tc, -kc * uc * dkap * inv_tc, 0
        return dp, du, a, b, dd, e, gv, gs, kap, dgv, dgs, reg

    def attempt(p, uc, f, uo, c, pt, p1, rt, kv, ks, iqs, rv, hh, depth):
        # One exponential Rosenbrock-Euler step of length hh from (p, uc) with F, J = f.
        # Returns the end state, F there, the piece's valve and slot masses, and whether
        # the error estimate h/2 phi1(hJ) R (R the nonlinear remainder) asks for halving.
        dp, du, a, b, dd, e = f[0], f[1], f[2], f[3], f[4], f[5]
        z00, z01, z10, z11 = hh * a, hh * b, hh * dd, hh * e
        a1, b1, a2, b2 = phi(z00, z01, z10, z11)
        v0, v1 = hh * dp, hh * du
        mv0, mv1 = z00 * v0 + z01 * v1, z10 * v0 + z11 * v1
        pe = p + a1 * v0 + b1 * mv0
        ue = uc + a1 * v1 + b1 * mv1
        ue = 0.0 if ue < 0.0 else (1.0 if ue > 1.0 else ue)
        split = depth < _MAX_DEPTH
        if pe > 0.0:
            f1 = ev(pe, ue, uo, c, pt, p1, rt, kv, ks, iqs, rv)
            dx0, dx1 = pe - p, ue - uc
            r0 = f1[0] - dp - (a * dx0 + b * dx1)
            r1 = f1[1] - du - (dd * dx0 + e * dx1)
            e0 = 0.5 * hh * (a1 * r0 + b1 * (z00 * r0 + z01 * r1))
            e1 = 0.5 * hh * (a1 * r1 + b1 * (z10 * r0 + z11 * r1))
            split = split and (abs(e0) > _TOL_P * (p if p > pe else pe) or abs(e1) > _TOL_U)
        elif split:
            return pe, ue, f, 0.0, 0.0, True
        else:
            # Far outside the linearisation and no halving left: keep the pressure.
            pe = p
            f1 = ev(pe, ue, uo, c, pt, p1, rt, kv, ks, iqs, rv)
        # Orifice masses over the piece from the linearised trajectory,
        # int (x - x0) dt = hh^2 phi2(hh J) F = hh (a2 v + b2 M v): exact for linear dynamics,
        # so a fast transient at the start of the step is integrated, not trapezoided.
        y0 = hh * (a2 * v0 + b2 * mv0)
        y1 = hh * (a2 * v1 + b2 * mv1)
        gv, gs = f[6], f[7]
        if svm:
            vi = uc * (hh * gv + f[9] * y0) + gv * y1
            si = uo * (hh * gs + f[10] * y0)
        else:
            vi = uo * (hh * gv + f[9] * y0)
            si = uc * (hh * gs + f[10] * y0) + gs * y1
        return pe, ue, f1, vi, si, split

    def ere(p, uc, f, uo, c, pt, p1, rt, kv, ks, iqs, rv, hh, depth):
        # attempt(), halved recursively while its error estimate asks for it.
        out = attempt(p, uc, f, uo, c, pt, p1, rt, kv, ks, iqs, rv, hh, depth)
        if not out[5]:
            return out
        return halves(p, uc, f, out[2], uo, c, pt, p1, rt, kv, ks, iqs, rv, hh, depth)

    def halves(p, uc, f, f1, uo, c, pt, p1, rt, kv, ks, iqs, rv, hh, depth):
        # Redo a rejected piece as two: halves, or split at the loop's saturation exit.
        ha = hb = 0.5 * hh
        reg = f[11]
        if reg and not svm and f1[11] != reg and f[8] > 0.0:
            # The slot loop leaves saturation inside the piece: while saturated the
            # opening is an exact exponential, so split where it meets the boundary
            # r = 1 or r = 0 (Cmu = u kap, kap frozen) instead of halving blindly.
            tg = 1.0 if reg > 0 else 0.0
            u_b = (c - tg / kc) / f[8]
            q = (uc - tg) / (u_b - tg) if u_b != tg else 0.0
            if q > 1.0:
                th = math.log(q) / (inv_tc * hh)
                if 0.0 < th < 1.0:
                    ha, hb = th * hh, (1.0 - th) * hh
        depth += 1
        pm, um, fm, va, sa, _ = ere(p, uc, f, uo, c, pt, p1, rt, kv, ks, iqs, rv, ha, depth)
        pe, ue, f1, vb, sb, _ = ere(pm, um, fm, uo, c, pt, p1, rt, kv, ks, iqs, rv, hb, depth)
        return pe, ue, f1, va + vb, sa + sb, False

    def idle(m0, p0, uo, pt, p1, rt, kv, ks, iqs, rv, h):
        # A commandless wing whose Cmu-loop opening is shut: a scalar plenum equation
        # (drain through the slot for SVM, equalisation with the tank otherwise), stepped
        # by the scalar exponential Rosenbrock-Euler step. None if its error is too large.
        pr = p1 if svm else pt
        d0 = p0 - pr
        if -_LIN * pr < d0 < _LIN * pr:
            # Within 1e-4 of equalising: the (cubic) band law is linear to 1e-9, G = k c1,
            # and the exponential relaxation towards the reservoir is exact.
            lam = rv * uo * (ks if svm else kv) * c1
            d1 = d0 * exp(-h * lam)
            pe = pr + d1
            m1 = pe / rv
            if svm:
                if d1 > 0.0:
                    dl = d1 / pe  # 1 - p1/pe; (1 - (p1/pe)^expj) by its series
                    vj = sqrt(jet * rt * expj * dl * (1.0 + 0.5 * (1.0 - expj) * dl))
                    cmu1 = uo * ks * c1 * d1 * vj * iqs
                else:
                    cmu1 = 0.0
                return m1, 0.0, m0 - m1, cmu1, pe
            return m1, m1 - m0, 0.0, 0.0, pe
        if svm:
            if p1 <= prc * p0:
                # Choked drain: dp/dt = -(rv uo ks psi*) p, linear, so exact while choked.
                pe = p0 * exp(-h * rv * uo * ks * psic)
                if p1 <= prc * pe:
                    m1 = pe / rv
                    x = (p1 / pe) ** expj
                    cmu1 = uo * ks * pe * psic * sqrt(jet * rt * (1.0 - x)) * iqs
                    return m1, 0.0, m0 - m1, cmu1, pe
        elif p0 <= prc * pt:
            # Choked feed from the tank: the inflow does not depend on the plenum pressure.
            pe = p0 + h * rv * uo * kv * pt * psic
            if pe <= prc * pt:
                m1 = pe / rv
                return m1, m1 - m0, 0.0, 0.0, pe
        if svm:
            if p0 > p1:
                g, _, dg = orifice(p0, p1, ks)
            else:
                g, dg, _ = orifice(p1, p0, ks)
                g = -g
            k = -rv * uo
        elif pt >= p0:
            g, dg, _ = orifice(pt, p0, kv)
            k = rv * uo
        else:
            g, _, dg = orifice(p0, pt, kv)
            g, dg, k = -g, -dg, rv * uo
        f0, lam = k * g, k * dg
        z = h * lam
        ph = 1.0 + z * (0.5 + z / 6.0) if -1.0e-5 < z < 1.0e-5 else expm1(z) / z
        pe = p0 + ph * h * f0
        lo = p0 if p0 < p1 else p1
        lo = lo if lo < pt else pt
        hi = p0 if p0 > p1 else p1
        hi = hi if hi > pt else pt
        pe = lo if pe < lo else (hi if pe > hi else pe)
        if svm:
            if pe > p1:
                g1 = orifice(pe, p1, ks)[0]
                x = (p1 / pe) ** expj
                cmu1 = uo * g1 * sqrt(jet * rt * (1.0 - x)) * iqs if x < 1.0 else 0.0
            else:
                g1 = -orifice(p1, pe, ks)[0]
                cmu1 = 0.0
        else:
            g1 = orifice(pt, pe, kv)[0] if pt >= pe else -orifice(pe, pt, kv)[0]
            cmu1 = 0.0
        err = 0.5 * h * ph * (k * g1 - f0 - lam * (pe - p0))
        if (err if err > 0.0 else -err) > _TOL_P * (p0 if p0 > pe else pe):
            return None
        m1 = pe / rv
        if svm:
            return m1, 0.0, m0 - m1, cmu1, pe
        return m1, m1 - m0, 0.0, cmu1, pe

    def kernel(m0, uc0, uo0, c, pt, p1, rt, kv, ks, iqs, h, eo, fo):
        rv = rt / vol
        p0 = m0 * rv
        if vam:
            tgo = kpv * (p1 + pset_g - p0)
            tgo = 0.0 if tgo < 0.0 else (1.0 if tgo > 1.0 else tgo)
        else:
            tgo = 1.0
        ubar = tgo + (uo0 - tgo) * fo  # mean of the other opening over the step
        out = None
        if c == 0.0 and uc0 == 0.0:
            out = idle(m0, p0, ubar, pt, p1, rt, kv, ks, iqs, rv, h)
        if out is not None:
            m1, vi, si, cmu1, pe = out
            ue = 0.0
        else:
            f0 = ev(p0, uc0, ubar, c, pt, p1, rt, kv, ks, iqs, rv)
            pe, ue, f1, vi, si, split = attempt(
                p0, uc0, f0, ubar, c, pt, p1, rt, kv, ks, iqs, rv, h, 0
            )
            if split:
                pe, ue, f1, vi, si, _ = halves(
                    p0, uc0, f0, f1, ubar, c, pt, p1, rt, kv, ks, iqs, rv, h, 0
                )
            if c == 0.0 and ue < _U_SNAP:
                # Commandless: the opening decays towards exactly 0; close it when it is
                # this small so the wing can take the scalar path.
                ue = 0.0
            # A plenum fed by the tank and drained to ambient stays within their pressures.
            lo = p0 if p0 < p1 else p1
            lo = lo if lo < pt else pt
            hi = p0 if p0 > p1 else p1
            hi = hi if hi > pt else pt
            pe = lo if pe < lo else (hi if pe > hi else pe)
            m1 = pe / rv
        if vam:
            # Corrector: the pressure loop's target moves linearly from tgo to tg1.
            tg1 = kpv * (p1 + pset_g - pe)
            tg1 = 0.0 if tg1 < 0.0 else (1.0 if tg1 > 1.0 else tg1)
            uo1 = tg1 + (uo0 - tgo) * eo - (tg1 - tgo) * fo
            uo1 = 0.0 if uo1 < 0.0 else (1.0 if uo1 > 1.0 else uo1)
        else:
            uo1 = tgo + (uo0 - tgo) * eo
        if out is not None:
            return m1, ue, uo1, vi, si, cmu1, pe
        cmu1 = (uo1 if svm else ue) * f1[8]
        # Close the plenum balance exactly: the residual goes to the orifices in
        # proportion to their conductances, i.e. to the flow that is the most sensitive to
        # the plenum pressure (a near-equalised valve), never to a shut orifice.
        res = (m1 - m0) - (vi - si)
        if svm:
            cv, cs = ue * f1[9], uo1 * f1[10]
        else:
            cv, cs = uo1 * f1[9], ue * f1[10]
        cv = cv if cv > 0.0 else -cv
        cs = cs if cs > 0.0 else -cs
        w = cv / (cv + cs) if cv + cs > 0.0 else 0.5
        vi += res * w
        si = vi - (m1 - m0)
        return m1, ue, uo1, vi, si, cmu1 if cmu1 > 0.0 else 0.0, pe

    return kernel


class AfcStepper:
    """The AFC system stepped in lockstep with the flight model.

    Parameters
    ----------
    params : AfcParams
        System parameters (metering, cut-in, failed compressor, initial tank pressure, ...).
    p1_pa, t1_k : float
        Ambient state used to build the initial (armed, idle) state [Pa], [K].
    time_s : float
        Model time of the initial state [s].

    Notes
    -----
    Call :meth:`advance` once per flight-model step. After it, the attributes named in
    :data:`SIGNAL_NAMES` hold the end-of-step values (step means for the slot mass flows);
    :meth:`signal_values` returns them as a tuple and :meth:`record` writes them into a
    preallocated array row. Overpressure events (a plenum rising above
    ``params.overpressure_psig``) are counted in ``overpressure_count`` and time-stamped in
    ``overpressure_times_s`` / ``overpressure_sides`` (``"port"``/``"stbd"``).
    """

    __slots__ = (
        "_c_cap",
        "_c_eta",
        "_c_k",
        "_c_wk",
        "_cda_s",
        "_cda_v",
        "_cut_in_g",
        "_cut_out_g",
        "_dt",
        "_eo",
        "_failed",
        "_fo",
        "_g_in",
        "_g_out",
        "_head_e_off",
        "_head_e_on",
        "_kernel",
        "_over_g",
        "_over_port",
        "_over_stbd",
        "_power",
        "_relief_g",
        "_s_ref",
        "_svm",
        "_v_t",
        "cmd_cmu_port",
        "cmd_cmu_stbd",
        "cmd_directional_cmu",
        "cmu_directional",
        "cmu_port",
        "cmu_stbd",
        "compressor_energy_j",
        "compressor_on",
        "compressor_on_time_s",
        "m_compressor_in_kg",
        "m_plenum_port_kg",
        "m_plenum_stbd_kg",
        "m_relief_vented_kg",
        "m_slot_out_kg",
        "m_tank_kg",
        "mdot_compressor_kg_s",
        "mdot_slot_port_kg_s",
        "mdot_slot_stbd_kg_s",
        "overpressure_count",
        "overpressure_sides",
        "overpressure_times_s",
        "p1_pa",
        "p_plenum_port_pa",
        "p_plenum_stbd_pa",
        "p_tank_pa",
        "params",
        "t1_k",
        "t_head_k",
        "time_s",
        "u_slot_port",
        "u_slot_stbd",
        "u_valve_port",
        "u_valve_stbd",
    )

    def __init__(
        self,
        params: AfcParams | None = None,
        *,
        p1_pa: float | None = None,
        t1_k: float | None = None,
        time_s: float = 0.0,
    ) -> None:
        from .constants import REFERENCE_P1_PA, REFERENCE_T1_K

        self.params = params if params is not None else AfcParams()
        p1 = REFERENCE_P1_PA if p1_pa is None else p1_pa
        t1 = REFERENCE_T1_K if t1_k is None else t1_k
        _check_ambient(p1, t1)
        if not math.isfinite(time_s):
            raise ValueError(f"time_s must be finite, got {time_s!r}")
        self._kernel = make_wing_kernel(self.params)
        self._cache_constants()
        self._dt = -1.0
        self._eo = self._fo = self._head_e_on = self._head_e_off = 0.0
        self.set_state(idle_state(self.params, p1, t1), p1_pa=p1, t1_k=t1, time_s=time_s)

    # ----------------------------------------------------------------------------- state I/O

    def set_state(self, state: AfcState, *, p1_pa: float, t1_k: float, time_s: float) -> None:
        """Replace the continuous state (tests, restarts); the switch is re-derived from it."""
        prm = self.params
        self.time_s = float(time_s)
        self.p1_pa, self.t1_k = p1_pa, t1_k
        self.m_tank_kg = state.m_tank_kg
        self.m_plenum_port_kg = state.m_plenum_port_kg
        self.m_plenum_stbd_kg = state.m_plenum_stbd_kg
        self.u_valve_port, self.u_valve_stbd = state.u_valve_port, state.u_valve_stbd
        self.u_slot_port, self.u_slot_stbd = state.u_slot_port, state.u_slot_stbd
        self.t_head_k = state.t_head_k
        self.m_compressor_in_kg = state.m_compressor_in_kg
        self.m_slot_out_kg = state.m_slot_out_kg
        self.compressor_on_time_s = state.on_time_s
        self.compressor_energy_j = state.on_time_s * prm.compressor.power_w
        self.m_relief_vented_kg = 0.0
        rt = R_AIR * t1_k
        self.p_tank_pa = self.m_tank_kg * rt / prm.tank_volume_m3
        self.p_plenum_port_pa = self.m_plenum_port_kg * rt / prm.plenum_volume_m3
        self.p_plenum_stbd_pa = self.m_plenum_stbd_kg * rt / prm.plenum_volume_m3
        self.compressor_on = (not prm.compressor_failed) and (
            self.p_tank_pa < p1_pa + prm.effective_cut_in_psig * PSI_PA
        )
        self.cmd_directional_cmu = self.cmd_cmu_port = self.cmd_cmu_stbd = 0.0
        self.cmu_port = self.cmu_stbd = self.cmu_directional = 0.0
        self.mdot_compressor_kg_s = 0.0
        self.mdot_slot_port_kg_s = self.mdot_slot_stbd_kg_s = 0.0
        self.overpressure_count = 0
        self.overpressure_times_s: list[float] = []
        self.overpressure_sides: list[str] = []
        self._over_port = self._over_stbd = False
        self._check_overpressure()

    @property
    def state(self) -> AfcState:
        """The continuous state as the named :class:`~systems.afc.model.AfcState`."""
        return AfcState(
            m_tank_kg=self.m_tank_kg,
            m_plenum_port_kg=self.m_plenum_port_kg,
            m_plenum_stbd_kg=self.m_plenum_stbd_kg,
            u_valve_port=self.u_valve_port,
            u_valve_stbd=self.u_valve_stbd,
            u_slot_port=self.u_slot_port,
            u_slot_stbd=self.u_slot_stbd,
            t_head_k=self.t_head_k,
            m_compressor_in_kg=self.m_compressor_in_kg,
            m_slot_out_kg=self.m_slot_out_kg,
            on_time_s=self.compressor_on_time_s,
        )

    @property
    def m_air_kg(self) -> float:
        """Air in the tank and both plenums [kg]."""
        return self.m_tank_kg + self.m_plenum_port_kg + self.m_plenum_stbd_kg

    @property
    def p_tank_psig(self) -> float:
        """Tank gauge pressure against the last ambient [psig]."""
        return (self.p_tank_pa - self.p1_pa) / PSI_PA

    @property
    def p_plenum_port_psig(self) -> float:
        """Port plenum gauge pressure [psig]."""
        return (self.p_plenum_port_pa - self.p1_pa) / PSI_PA

    @property
    def p_plenum_stbd_psig(self) -> float:
        """Starboard plenum gauge pressure [psig]."""
        return (self.p_plenum_stbd_pa - self.p1_pa) / PSI_PA

    def signal_values(self) -> tuple[float, ...]:
        """The signals of :data:`SIGNAL_NAMES` (SI; booleans as 0/1), in that order."""
        return (
            self.time_s,
            self.cmd_directional_cmu,
            self.cmd_cmu_port,
            self.cmd_cmu_stbd,
            self.cmu_port,
            self.cmu_stbd,
            self.cmu_directional,
            self.p1_pa,
            self.p_tank_pa,
            self.p_plenum_port_pa,
            self.p_plenum_stbd_pa,
            self.u_valve_port,
            self.u_valve_stbd,
            self.u_slot_port,
            self.u_slot_stbd,
            1.0 if self.compressor_on else 0.0,
            self.mdot_compressor_kg_s,
            self.t_head_k,
            self.mdot_slot_port_kg_s,
            self.mdot_slot_stbd_kg_s,
            float(self.overpressure_count),
            self.m_tank_kg + self.m_plenum_port_kg + self.m_plenum_stbd_kg,
            self.m_compressor_in_kg,
            self.m_slot_out_kg,
            self.m_relief_vented_kg,
            self.compressor_on_time_s,
            self.compressor_energy_j,
        )

    def record(self, row: MutableSequence[float]) -> None:
        """Write :meth:`signal_values` into ``row`` (e.g. ``history[k]`` of a float array)."""
        row[:] = self.signal_values()

    # ---------------------------------------------------------------------------------- step

    def _cache_constants(self) -> None:
        # Hot-path constants as plain floats (attribute chains cost more than the arithmetic).
        prm = self.params
        c = prm.compressor
        self._v_t = prm.tank_volume_m3
        self._relief_g = c.relief_psig * PSI_PA
        self._cut_out_g = prm.cut_out_psig * PSI_PA
        self._cut_in_g = prm.effective_cut_in_psig * PSI_PA
        self._over_g = prm.overpressure_psig * PSI_PA
        self._failed = prm.compressor_failed
        self._svm = prm.metering is Metering.SVM
        self._s_ref = prm.s_ref_m2
        self._cda_v = prm.supply_valve.cd_area_m2
        self._cda_s = prm.slot.cd_area_m2
        self._c_k = (c.polytropic_index - 1.0) / c.polytropic_index
        self._c_wk = c.power_w * self._c_k
        self._c_eta = c.eta_coeffs
        self._c_cap = c.displacement_m3_s
        self._power = c.power_w
        self._g_in = prm.head.conductance_in_w_k
        self._g_out = prm.head.conductance_out_w_k

    def set_compressor_failed(self, failed: bool) -> None:
        """Fail (``True``) or restore the compressor from the next step on.

        ``params.compressor_failed`` is the initial setting; this switches it during a run
        (a failure injected by a flight script). A failed compressor stops at once.
        """
        if not isinstance(failed, bool | int) or failed not in (0, 1):
            raise ValueError(f"failed must be a bool, got {failed!r}")
        self._failed = bool(failed)
        if self._failed:
            self.compressor_on = False

    @property
    def compressor_failed(self) -> bool:
        """Whether the compressor is failed now (see :meth:`set_compressor_failed`)."""
        return self._failed

    def _set_dt(self, dt: float) -> None:
        prm = self.params
        tau_o = prm.slot_lag_s if prm.metering is Metering.SVM else prm.valve_lag_s
        self._eo = math.exp(-dt / tau_o)
        self._fo = (1.0 - self._eo) * tau_o / dt
        h = prm.head
        g_on = h.conductance_in_w_k + h.conductance_out_w_k
        self._head_e_on = math.exp(-dt * g_on / h.heat_capacity_j_k)
        self._head_e_off = math.exp(-dt * h.conductance_out_w_k / h.heat_capacity_j_k)
        self._dt = dt

    def _check_overpressure(self) -> None:
        p_over = self.p1_pa + self.params.overpressure_psig * PSI_PA
        over = self.p_plenum_port_pa > p_over
        if over and not self._over_port:
            self.overpressure_count += 1
            self.overpressure_times_s.append(self.time_s)
            self.overpressure_sides.append("port")
        self._over_port = over
        over = self.p_plenum_stbd_pa > p_over
        if over and not self._over_stbd:
            self.overpressure_count += 1
            self.overpressure_times_s.append(self.time_s)
            self.overpressure_sides.append("stbd")
        self._over_stbd = over

    def advance(
        self,
        cmd_directional_cmu: float,
        p1_pa: float,
        t1_k: float,
        qbar_pa: float,
        dt_s: float,
    ) -> tuple[float, float]:
        """Advance the system by ``dt_s`` with the inputs held over the step.

        Parameters
        ----------
        cmd_directional_cmu : float
            Directional Cmu command (positive rolls right: the port wing blows) [-].
        p1_pa, t1_k : float
            Ambient pressure [Pa] and temperature [K] (compressor suction, jet exit).
        qbar_pa : float
            Free-stream dynamic pressure [Pa], > 0.
        dt_s : float
            Step length [s], > 0.

        Returns
        -------
        tuple of float
            (cmu_port, cmu_stbd) at the end of the step, both >= 0 [-].

        Raises
        ------
        ValueError
            Non-finite or non-physical input, or a non-finite result (never carried on).
        """
        s = cmd_directional_cmu + p1_pa + t1_k + qbar_pa + dt_s
        if s - s != 0.0 or p1_pa <= 0.0 or t1_k <= 0.0 or qbar_pa <= 0.0 or dt_s <= 0.0:
            _raise_bad_input(cmd_directional_cmu, p1_pa, t1_k, qbar_pa, dt_s)
        if dt_s != self._dt:
            self._set_dt(dt_s)
        h = dt_s
        rt = R_AIR * t1_k
        v_t = self._v_t
        # Relief valve: a tank above the relief pressure (ambient changed) vents down to it.
        m_relief = (p1_pa + self._relief_g) * v_t / rt
        m_t = self.m_tank_kg
        if m_t > m_relief:
            self.m_relief_vented_kg += m_t - m_relief
            m_t = m_relief
        p_t = m_t * rt / v_t
        on = self.compressor_on
        if self._failed:
            on = False
        elif on:
            if p_t >= p1_pa + self._cut_out_g:
                on = False
        elif p_t < p1_pa + self._cut_in_g:
            on = True
        if on:
            # physics.compressor_mass_flow and discharge_temperature, inlined.
            cap = p1_pa / rt * self._c_cap
            pr_c = p_t / p1_pa
            x = pr_c**self._c_k if pr_c > 1.0 else 1.0
            # x - 1 can round to zero for a pressure ratio a few ulp above 1: the flow
            # formula diverges there and the displacement cap is the answer.
            if x > 1.0:
                c2, c1, c0 = self._c_eta
                eta = (c2 * pr_c + c1) * pr_c + c0
                mdc = eta * self._c_wk / (rt * (x - 1.0)) if eta > 0.0 else 0.0
                if mdc > cap:
                    mdc = cap
            else:
                x = 1.0
                mdc = cap
            if mdc * h > m_relief - m_t:
                mdc = (m_relief - m_t) / h if m_relief > m_t else 0.0
            g_in, g_out = self._g_in, self._g_out
            t_inf = (g_in * t1_k * x + g_out * t1_k) / (g_in + g_out)
            self.t_head_k = t_inf + (self.t_head_k - t_inf) * self._head_e_on
            self.compressor_on_time_s += h
            self.compressor_energy_j += self._power * h
        else:
            mdc = 0.0
            self.t_head_k = t1_k + (self.t_head_k - t1_k) * self._head_e_off
        self.compressor_on = on
        self.mdot_compressor_kg_s = mdc

        if cmd_directional_cmu >= 0.0:
            c_port, c_stbd = cmd_directional_cmu, 0.0
        else:
            c_port, c_stbd = 0.0, -cmd_directional_cmu
        isq = 1.0 / math.sqrt(rt)
        kv, ks = self._cda_v * isq, self._cda_s * isq
        iqs = 1.0 / (qbar_pa * self._s_ref)
        eo, fo = self._eo, self._fo
        kernel = self._kernel
        if self._svm:
            m_p, uv_p, us_p, v_p, s_p, cmu_p, pp = kernel(
                self.m_plenum_port_kg, self.u_valve_port, self.u_slot_port,
                c_port, p_t, p1_pa, rt, kv, ks, iqs, h, eo, fo,
            )  # fmt: skip
            m_s, uv_s, us_s, v_s, s_s, cmu_s, ps = kernel(
                self.m_plenum_stbd_kg, self.u_valve_stbd, self.u_slot_stbd,
                c_stbd, p_t, p1_pa, rt, kv, ks, iqs, h, eo, fo,
            )  # fmt: skip
        else:
            m_p, us_p, uv_p, v_p, s_p, cmu_p, pp = kernel(
                self.m_plenum_port_kg, self.u_slot_port, self.u_valve_port,
                c_port, p_t, p1_pa, rt, kv, ks, iqs, h, eo, fo,
            )  # fmt: skip
            m_s, us_s, uv_s, v_s, s_s, cmu_s, ps = kernel(
                self.m_plenum_stbd_kg, self.u_slot_stbd, self.u_valve_stbd,
                c_stbd, p_t, p1_pa, rt, kv, ks, iqs, h, eo, fo,
            )  # fmt: skip
        m_t += mdc * h - v_p - v_s
        chk = m_t + m_p + m_s + cmu_p + cmu_s
        if chk - chk != 0.0 or m_t <= 0.0:
            _raise_bad_result(m_t, m_p, m_s, cmu_p, cmu_s)

        self.m_tank_kg = m_t
        self.m_plenum_port_kg, self.m_plenum_stbd_kg = m_p, m_s
        self.u_valve_port, self.u_valve_stbd = uv_p, uv_s
        self.u_slot_port, self.u_slot_stbd = us_p, us_s
        self.m_compressor_in_kg += mdc * h
        self.m_slot_out_kg += s_p + s_s
        self.mdot_slot_port_kg_s = s_p / h
        self.mdot_slot_stbd_kg_s = s_s / h
        self.p_tank_pa = m_t * rt / v_t
        self.p_plenum_port_pa, self.p_plenum_stbd_pa = pp, ps
        self.p1_pa, self.t1_k = p1_pa, t1_k
        self.cmd_directional_cmu = cmd_directional_cmu
        self.cmd_cmu_port, self.cmd_cmu_stbd = c_port, c_stbd
        self.cmu_port, self.cmu_stbd = cmu_p, cmu_s
        self.cmu_directional = cmu_p - cmu_s
        self.time_s += h
        p_over = p1_pa + self._over_g
        if (pp > p_over) != self._over_port or (ps > p_over) != self._over_stbd:
            self._check_overpressure()
        return cmu_p, cmu_s


def _check_ambient(p1_pa: float, t1_k: float) -> None:
    if not (math.isfinite(p1_pa) and p1_pa > 0.0):
        raise ValueError(f"p1_pa (ambient pressure) must be finite and > 0, got {p1_pa!r}")
    if not (math.isfinite(t1_k) and t1_k > 0.0):
        raise ValueError(f"t1_k (ambient temperature) must be finite and > 0, got {t1_k!r}")


def _raise_bad_input(cmd: float, p1: float, t1: float, qbar: float, dt: float) -> None:
    if not math.isfinite(cmd):
        raise ValueError(f"cmd_directional_cmu must be finite, got {cmd!r}")
    _check_ambient(p1, t1)
    if not (math.isfinite(qbar) and qbar > 0.0):
        raise ValueError(f"qbar_pa (dynamic pressure) must be finite and > 0, got {qbar!r}")
    raise ValueError(f"dt_s must be finite and > 0, got {dt!r}")


def _raise_bad_result(m_t: float, m_p: float, m_s: float, cmu_p: float, cmu_s: float) -> None:
    for name, v in (
        ("tank air mass", m_t),
        ("port plenum air mass", m_p),
        ("starboard plenum air mass", m_s),
        ("cmu_port", cmu_p),
        ("cmu_stbd", cmu_s),
    ):
        if not math.isfinite(v) or (name == "tank air mass" and v <= 0.0):
            raise ValueError(f"AFC step produced an invalid {name}: {v!r}")
    raise ValueError("AFC step produced an invalid state")
