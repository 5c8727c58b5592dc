"""Compiled inner loops (numba) of the two model modes.

One call integrates ``n_steps`` fixed steps ``dt`` and writes the outer-ring acceleration
of every step (the step's mean acceleration, i.e. an exact box average) plus the
plotted states every ``rec_every`` steps. State arrays are updated in place, so calls
chain block after block. Return value: 0 = ok, 1 = non-finite or runaway state.

Integrator: semi-implicit (symplectic) Euler -- velocities from the forces at the start of
the step, then positions from the new velocities. Stable for omega_max * dt < 2; the
Hertz contact modes of the balls (~30 kHz) give omega*dt ~ 0.5 at the 2.5 us default step.
The EHL traction is stiff at low rolling speed (d f_T / d u_slip = mu_max F_N /
(s u_roll)); it is integrated implicitly per ball (linearised backward Euler on the
ball's tangential velocity and spin, a 2x2 solve, with the film's relaxation lag folded
in), which is unconditionally stable.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .defect_geometry import contact_drop

__all__ = ['KNEE_EVERY', 'FAST_OMEGA_DT', 'traction_knee', 'traction_relaxation_weight',
           'film_theta_weight', 'film_traction', 'tanh_fast', 'film_traction_secant',
           'film_step_fast', 'hertz_damped_force', 'series_hertz_deflection',
           'series_hertz_deflection_from', 'step_rings', 'step_rings_kick_drift', 'multibody_run',
           'multibody_run_fast', 'reduced_run']

# fast-math without 'nnan'/'ninf', so that the divergence check (isfinite) stays valid, and
# without 'reassoc' and 'contract': numba links a second copy of a kernel's callees into the
# wrapper's module and optimises it there again (the linking scheme discussed in
# numba/numba#9570); reassociation and fused multiply-adds let the copies round differently, so
# the bits depended on the cache state and on what the process had compiled before
# (test_cache_state.py); for the same reason the kernels' callees are inlined (inline='always'),
# not linked as separately compiled, cached functions: a cached callee's code is its first
# caller's (the one exception, _multibody_fast_steps, has its only caller's flags)
_FASTMATH = {'nsz', 'arcp', 'afn'}

# indices of the parameter vector P
(P_Z, P_RB, P_RI, P_RO, P_CR, P_KI, P_KO, P_KC, P_KG, P_MB, P_IB, P_MI, P_MO, P_MC, P_IC,
 P_FR, P_G, P_KH, P_CH, P_DFAC, P_V0MIN, P_MUMAX, P_KNEE, P_UMIN, P_CDRAG, P_CSPIN, P_RM,
 P_CP, P_CG, P_CCAGE, P_C1, P_S1, P_KTOT, P_FTF, P_SLIP, P_SQ, P_HMIN, P_HON,
 P_BI, P_BO, P_HCI, P_HCO, P_PCI, P_PCO, P_ETA, P_ALPHA, P_KBAR, P_LEN) = range(48)
# indices of the defect vector D: kind (0 none, 1 outer race, 2 inner race, 3 ball),
# half length [m], depth [m], angle [rad], r_eff inner [m], r_eff outer [m], cos of the
# angular half width used to skip far balls
D_KIND, D_HALF, D_DEPTH, D_ANGLE, D_REFFI, D_REFFO, D_COSLIM, D_LEN = range(8)
# ring/cage state vector S
# (fast integrator only: S_NEAR 1 if the last step was taken in substeps over the defect;
# S_AXP / S_AYP the outer ring's velocity change [m/s] of the last step so far, without its
# closing half kick, see multibody_run_fast)
(S_XI, S_YI, S_VXI, S_VYI, S_THI, S_XO, S_YO, S_VXO, S_VYO, S_XC, S_YC, S_VXC, S_VYC,
 S_THC, S_WC, S_NEAR, S_AXP, S_AYP, S_LEN) = range(19)
# ball state columns (B_DR: the ball's radius minus the nominal one [m], a constant)
B_X, B_Y, B_VX, B_VY, B_PHI, B_W, B_DR, B_LEN = range(8)
# per-ball contact state columns: impact velocities of the inner / outer / pocket contacts
# (seed Eq. 1's delta_dot_0) and the traction coefficients carried by the inner / outer films
# and their traction-law scales s (kernels.traction_knee, refreshed every KNEE_EVERY steps);
# fast integrator only: the Hertz share of the pocket contact's deflection [m] (warm start of
# series_hertz_deflection_from; 0 = none)
C_V0I, C_V0O, C_V0P, C_MUI, C_MUO, C_SI, C_SO, C_XP, C_LEN = range(9)
# fast integrator: rows of its per-ball scratch of a (sub)step (one column per ball), inner
# race: unit normal from the ring centre to the ball, Hertz deflection without a defect's
# drop [m] and its square root (0 when open), approach speed [m/s], slip and rolling speeds
# [m/s]; the same for the outer race; cage pocket: its direction cos / sin, the ball's offset
# along the pitch tangent [m] and its speed along it [m/s], and the pocket's force on the ball
# [N] (x, y)
(G_NX, G_NY, G_DI, G_SQI, G_DDI, G_USI, G_URI,
 G_MX, G_MY, G_DO, G_SQO, G_DDO, G_USO, G_URO, G_CJ, G_SJ, G_E, G_RELV, G_FCX, G_FCY,
 G_LEN) = range(21)
# the light-load traction scale changes with the load and speed over the contact transit
# time (>= 50 us); it is re-evaluated every 8 steps (~20 us) and on every contact onset
KNEE_EVERY = 8
# fast integrator: the normal contact stiffness of a ball beyond what the explicit step
# resolves, omega dt > FAST_OMEGA_DT, is integrated implicitly (multibody_run_fast)
FAST_OMEGA_DT = 1.5


@njit(cache=True, inline='always')
def traction_knee(sr_knee, mu_max, load_cbrt, speed_factor, c_h, c_p, eta0_pa_s, alpha_pa_inv):
    """Slide-to-roll ratio scale ``s`` of the traction law ``mu = mu_max tanh(SR / s)`` [-].

    Two regimes of an EHL film in series (the Maxwell picture of Johnson & Tevaarwerk 1977):
    the lubricant's limiting curve (``sr_knee``, catalog; elastic-plastic film at high
    pressure), and the Newtonian film at light load, whose shear stress is
    ``eta(p) u_s / h`` -- with ``u_s = SR u`` it gives ``mu = SR / s_N``,
    ``s_N = mu_max h p / (eta(p) u)``. ``s = sr_knee + s_N``: the initial slope of the
    curve is the series combination. p = mean Hertz pressure ``c_p Q^(1/3)``, ``eta(p) =
    eta0 exp(alpha p)`` (Barus), h = Hamrock-Dowson central film ``c_h u^0.67 Q^-0.067``
    (``ehl.film_coefficients``), u = entrainment speed, so ``s_N = mu_max c_h p u^-0.33
    Q^-0.067 exp(-alpha p) / eta0``. At the load-zone centre (p ~ 1 GPa) s_N ~ 1e-6 and the
    catalog curve governs; a ball entering the load zone (Q of a few N, p ~ 0.2-0.4 GPa) is
    in the Newtonian regime, s_N ~ 0.1-3: it is gripped progressively as its load rises.

    Parameters
    ----------
    sr_knee, mu_max : float
        Limiting traction curve: knee [-] and limiting coefficient [-].
    load_cbrt : float
        Cube root of the normal load, Q^(1/3) (> 0) [N^(1/3)].
    speed_factor : float
        ``u^-0.33`` of the entrainment speed u [m/s] (computed once per step).
    c_h, c_p : float
        Film coefficient [m (s/m)^0.67 N^0.067] and pressure coefficient [Pa N^-1/3].
    eta0_pa_s, alpha_pa_inv : float
        Ambient viscosity [Pa s] and pressure-viscosity coefficient [1/Pa].
    """
    p = c_p * load_cbrt
    return sr_knee + mu_max * c_h * p * speed_factor / eta0_pa_s * math.exp(
        -0.201 * math.log(load_cbrt) - alpha_pa_inv * p)


@njit(cache=True, inline='always')
def traction_relaxation_weight(dt_s, half_width_m, rolling_speed_m_s):
    """Weight ``lam`` of the backward-Euler step of the contact's traction relaxation [-].

    The traction coefficient of an EHL contact follows the slip with a first-order lag:
    ``tau d(mu)/dt + mu = mu_ss(SR)``, ``tau = 2 b / u_r`` -- the time the lubricant takes
    to cross the contact (length 2 b in the rolling direction, rolling speed u_r): each fluid
    element enters unstressed and builds its shear stress on the way through (Maxwell
    viscoelastic film, Johnson & Tevaarwerk 1977; the 'relaxation length' of transient
    rolling contact, Kalker 1990, is of the order of the contact length). The step
    ``mu_new = mu_old + lam (mu_ss - mu_old)`` with ``lam = (dt/tau) / (1 + dt/tau)`` is
    unconditionally stable.

    Parameters
    ----------
    dt_s : float
        Step [s].
    half_width_m : float
        Hertz contact semi-axis b in the rolling direction [m].
    rolling_speed_m_s : float
        Mean rolling speed of the two surfaces (> 0) [m/s].
    """
    r = dt_s * rolling_speed_m_s / (2.0 * half_width_m)
    return r / (1.0 + r)


@njit(cache=True, inline='always')
def film_theta_weight(dt_s, half_width_m, rolling_speed_m_s):
    """``(theta, 1 / theta, lam)`` of the fast integrator's film step (theta-method) [-].

    theta = 1/2 (trapezoidal rule: second order, no numerical damping; Hairer & Wanner,
    Solving ODE II, Sec. IV.3) while the step is shorter than the film's relaxation time
    ``tau = 2 b / u_r``; beyond, ``1 - tau / (2 dt)``, rising to 1 (backward Euler, L-stable)
    so that a film much faster than the step is not left ringing. ``lam`` is
    :func:`traction_relaxation_weight` at ``theta dt``; all from the one ratio ``dt / tau``.
    """
    r = dt_s * rolling_speed_m_s / (2.0 * half_width_m)
    if r <= 1.0:
        th, ith = 0.5, 2.0
    else:
        th = 1.0 - 0.5 / r
        ith = 1.0 / th
    tr = th * r
    return th, ith, tr / (1.0 + tr)


@njit(cache=True, inline='always')
def film_traction(slip_speed, roll_speed, normal_force, mu_old, scale, mu_max, lam):
    """One step of a contact's EHL traction: ``(f_T [N], d f_T / d slip_speed [N s/m])``.

    The steady coefficient ``-mu_max tanh(SR / scale)`` at the slide-to-roll ratio
    ``SR = slip_speed / roll_speed`` (speeds [m/s]; ``scale`` from :func:`traction_knee`),
    reached from the film's ``mu_old`` with the relaxation weight ``lam``
    (:func:`traction_relaxation_weight`), times the normal force [N]. The derivative is
    what the implicit ball step linearises.
    """
    isr = 1.0 / (scale * roll_speed)
    th = math.tanh(slip_speed * isr)
    mu = mu_old + lam * (-mu_max * th - mu_old)
    return mu * normal_force, lam * mu_max * normal_force * isr * (1.0 - th * th)


@njit(cache=True, inline='always')
def tanh_fast(x):
    """tanh(x) to double precision (relative error < 1e-15), ~3x cheaper than ``math.tanh``
    (libm) in the kernel: Lambert's continued fraction truncated after x^2/13 for |x| <= 0.5,
    ``(1 - e) / (1 + e)`` with ``e = exp(-2|x|)`` beyond (no cancellation there).
    """
    a = abs(x)
    if a <= 0.5:
        x2 = x * x
        return x * (135135.0 + x2 * (17325.0 + x2 * (378.0 + x2))) / (
            135135.0 + x2 * (62370.0 + x2 * (3150.0 + 28.0 * x2)))
    e = math.exp(-2.0 * a)
    t = (1.0 - e) / (1.0 + e)
    return t if x > 0.0 else -t


@njit(cache=True, inline='always')
def film_traction_secant(slip_speed, roll_speed, mu_old, scale, mu_max, lam):
    """One step of a contact's EHL traction for the fast integrator, per newton of normal
    force: ``(mu [-], g [s/m])``, the traction ``f_T = mu F_N`` and its slope ``g F_N``.

    ``mu`` is the coefficient of :func:`film_traction`; ``g`` is the *secant* slope of the
    steady law through the origin, ``lam mu_max tanh(x) / (x s u_r)`` with ``x = SR / s``,
    instead of its tangent ``... (1 - tanh^2 x)``. The implicit ball step then takes the
    steady traction as ``-mu_max (tanh(x_0) / x_0) x_new``: it always opposes the
    end-of-step slip. With the tangent, a contact in gross slip (|SR| beyond the knee, where
    the tangent vanishes) saw only its start-of-step slip -- an explicit, one-step-delayed
    relay -- and at steps where the slip crosses the knee within one step (6.5 us, 100 rpm)
    the trapezoidal film step sustained a numerical stick-slip limit cycle of the ball's spin
    (docs/model.md, Fast integrator). For |x| << 1 both slopes agree to O(x^2). tanh by
    :func:`tanh_fast` (same values to 1e-15).
    """
    isr = 1.0 / (scale * roll_speed)
    x = slip_speed * isr
    th = tanh_fast(x)
    mu = mu_old + lam * (-mu_max * th - mu_old)
    sec = th / x if abs(x) > 1e-4 else 1.0 - x * x * (1.0 / 3.0)
    return mu, lam * mu_max * isr * sec


@njit(cache=True, inline='always')
def film_step_fast(dt_s, half_width_m, slip_speed, roll_speed, mu_old, scale, mu_max):
    """One film step of the fast integrator: ``(theta, 1 / theta, mu, g)``, the values of
    :func:`film_theta_weight` and :func:`film_traction_secant` (same arguments), in one
    division where the step is shorter than the film's relaxation time (theta = 1/2) and
    ``|x| = |SR / s| <= 1/2`` (almost every loaded contact): ``lam = a / (a + 4 b)`` with
    ``a = dt u_r``, and ``tanh_fast``'s fraction ``x P(x^2) / Q(x^2)`` with numerator and
    denominator times ``d^6`` (``d = s u_r``; polynomials ``p``, ``q`` in ``u_s^2``, ``d^2``),
    so that ``lam`` and ``lam tanh(x) / (x d) = lam p / (d q)`` share the division
    ``1 / ((a + 4 b) d q)``. The kernel's step is bound by its chain of dependent divisions
    and square roots, not by their number. Elsewhere it calls the two functions.
    """
    a = dt_s * roll_speed
    d = scale * roll_speed
    u = slip_speed
    if a <= 2.0 * half_width_m and abs(u) <= 0.5 * d:
        u2 = u * u
        d2 = d * d
        p = d2 * (d2 * (135135.0 * d2 + 17325.0 * u2) + 378.0 * u2 * u2) + u2 * u2 * u2
        q = d2 * (d2 * (135135.0 * d2 + 62370.0 * u2) + 3150.0 * u2 * u2) + 28.0 * u2 * u2 * u2
        dq = d * q
        inv = 1.0 / ((a + 4.0 * half_width_m) * dq)
        lam_sec = a * p * inv          # lam tanh(x) / (x d) [s/m]
        lam = a * dq * inv
        return 0.5, 2.0, mu_old - lam * mu_old - mu_max * u * lam_sec, mu_max * lam_sec
    th, ith, lam = film_theta_weight(dt_s, half_width_m, roll_speed)
    mu, g = film_traction_secant(slip_speed, roll_speed, mu_old, scale, mu_max, lam)
    return th, ith, mu, g


@njit(cache=True, inline='always')
def hertz_damped_force(delta_m, delta_dot_m_s, k_n, delta_dot0_m_s, damping_factor):
    """Normal contact force of seed Eq. 1 (Hertz with Lankarani-Nikravesh dissipation) [N].

    ``f = K_n delta^1.5 (1 + damping_factor * delta_dot / delta_dot0)``, with
    ``damping_factor = 3 (1 - c_e^2) / 4`` (c_e: coefficient of restitution), never
    negative (no adhesion). ``delta`` > 0 is the deflection [m], ``delta_dot`` its rate
    (> 0 approaching) [m/s], ``delta_dot0`` the approach speed at the contact's onset [m/s].

    References: H. M. Lankarani, P. E. Nikravesh, J. Mech. Des. 112 (1990) 369-376;
    P. Flores et al., Kinematics and dynamics of multibody systems with imperfect joints,
    Springer 2008.
    """
    f = (k_n * delta_m * math.sqrt(delta_m)
         * (1.0 + damping_factor * delta_dot_m_s / delta_dot0_m_s))
    return f if f > 0.0 else 0.0


@njit(cache=True, inline='always')
def series_hertz_deflection(delta_m, ratio):
    """Hertz share x [m] of the deflection ``delta_m`` of a Hertz contact in series with a
    linear spring: solves ``x + ratio x^1.5 = delta`` (``ratio = K_n / k_lin``, [m^-1/2]);
    the force is then ``K_n x^1.5``. Newton from the smaller of the two one-spring limits
    (the root lies below it; the function is convex, so the iterates decrease to it).
    """
    if ratio <= 0.0:
        return delta_m
    x = min(delta_m, (delta_m / ratio) ** (2.0 / 3.0))
    for _ in range(4):
        sx = math.sqrt(x)
        x -= (x + ratio * x * sx - delta_m) / (1.0 + 1.5 * ratio * sx)
    return x


@njit(cache=True, inline='always')
def series_hertz_deflection_from(delta_m, ratio, x_prev_m):
    """:func:`series_hertz_deflection` warm-started from the previous step's root
    ``x_prev_m`` (> 0; else the cold start): Newton until the update is below 1e-12 of the
    deflection, at most 4 iterations. From either side of the root the iterates stay
    positive (convex function: from below the first one lands above the root, then they
    decrease to it); a pocket contact's deflection changes by a few % per step, so one or
    two iterations suffice instead of the cold start's pow and four iterations.
    """
    if ratio <= 0.0:
        return delta_m
    if x_prev_m <= 0.0:
        return series_hertz_deflection(delta_m, ratio)
    x = min(x_prev_m, delta_m)
    for _ in range(4):
        sx = math.sqrt(x)
        dx = (x + ratio * x * sx - delta_m) / (1.0 + 1.5 * ratio * sx)
        x -= dx
        if abs(dx) <= 1e-12 * delta_m:
            break
    return x


@njit(cache=True, inline='always')
def _arc(nx, ny, ux, uy, radius):
    """Arc length [m] on a circle of ``radius`` between unit directions n and u."""
    return radius * math.atan2(ux * ny - uy * nx, ux * nx + uy * ny)


@njit(cache=True, inline='always')
def step_rings(S, acc, k, dt, mi, mo, fxi, fyi, fxo, fyo, xi, yi, thi, wi, vxi, vyi, xo, yo, vxo,
               vyo):
    """One semi-implicit Euler step of the inner ring (+ shaft share) and the outer ring
    (+ housing) under the summed forces [N]; masses in kg, step ``dt`` in s.

    Writes the new velocities and positions into the state ``S`` and the outer ring's
    acceleration [m/s^2] (what the housing sensors see) into ``acc[k]``; the inner ring's
    rotation follows the imposed shaft speed ``wi`` [rad/s]. Returns the new
    (vxi, vyi, vxo, vyo) [m/s]. Shared by both kernels.
    """
    axo = fxo / mo
    ayo = fyo / mo
    acc[k, 0] = axo
    acc[k, 1] = ayo
    vxi += dt * fxi / mi
    vyi += dt * fyi / mi
    S[S_VXI] = vxi
    S[S_VYI] = vyi
    S[S_XI] = xi + dt * vxi
    S[S_YI] = yi + dt * vyi
    S[S_THI] = thi + dt * wi
    vxo += dt * axo
    vyo += dt * ayo
    S[S_VXO] = vxo
    S[S_VYO] = vyo
    S[S_XO] = xo + dt * vxo
    S[S_YO] = yo + dt * vyo
    return vxi, vyi, vxo, vyo


@njit(cache=True, inline='always')
def step_rings_kick_drift(S, kick, drift, mi, mo, fxi, fyi, fxo, fyo, xi, yi, thi, wi, vxi, vyi,
                          xo, yo, vxo, vyo):
    """:func:`step_rings` with separate velocity (``kick``) and position (``drift``) weights
    [s], for the fast integrator's variable (sub)steps: the staggered velocity of symplectic
    Euler is kicked by the mean ``(h_prev + h) / 2`` of the two steps around a change of
    step, so that a change of step size does not shift it (variable-step leapfrog).
    Returns the new (vxi, vyi, vxo, vyo) [m/s]; the outer ring's force / mass is the caller's.
    """
    vxi += kick * fxi / mi
    vyi += kick * fyi / mi
    S[S_VXI] = vxi
    S[S_VYI] = vyi
    S[S_XI] = xi + drift * vxi
    S[S_YI] = yi + drift * vyi
    S[S_THI] = thi + drift * wi
    vxo += kick * fxo / mo
    vyo += kick * fyo / mo
    S[S_VXO] = vxo
    S[S_VYO] = vyo
    S[S_XO] = xo + drift * vxo
    S[S_YO] = yo + drift * vyo
    return vxi, vyi, vxo, vyo


@njit(cache=True, inline='always')
def _multibody_parameters(P, D, omega0, wc0):
    """The parameters both multibody loops read from ``P`` and ``D`` (P_*, D_* indices), as one
    tuple; ``omega0``, ``wc0``: the shaft and cage speed at the start [rad/s] (the first film
    entrainment factor)."""
    Z = int(P[P_Z])
    rb, ri, ro, cr = P[P_RB], P[P_RI], P[P_RO], P[P_CR]
    ki, ko, kc, kg = P[P_KI], P[P_KO], P[P_KC], P[P_KG]
    mb, ib, mi, mo, mc, ic = P[P_MB], P[P_IB], P[P_MI], P[P_MO], P[P_MC], P[P_IC]
    fr, grav, kh, ch = P[P_FR], P[P_G], P[P_KH], P[P_CH]
    dfac, v0min, mumax, knee, umin = P[P_DFAC], P[P_V0MIN], P[P_MUMAX], P[P_KNEE], P[P_UMIN]
    cdrag, cspin, rm, cp, cg, ccage = P[P_CDRAG], P[P_CSPIN], P[P_RM], P[P_CP], P[P_CG], P[P_CCAGE]
    c1, s1 = P[P_C1], P[P_S1]
    sq, hmin, hon = P[P_SQ], P[P_HMIN], P[P_HON]
    bci, bco = P[P_BI], P[P_BO]
    bmin = 1e-9
    hci, hco, pci, pco, eta0, alpha = P[P_HCI], P[P_HCO], P[P_PCI], P[P_PCO], P[P_ETA], P[P_ALPHA]
    fmin = 1e-12
    bar_ratio = kc / P[P_KBAR] if P[P_KBAR] > 0.0 else 0.0
    k3i, k3o = ki ** (1.0 / 3.0), ko ** (1.0 / 3.0)
    ufac = (abs(omega0 - wc0) * ri + umin) ** -0.33
    dkind = int(D[D_KIND])
    dhalf, ddepth, dang, reffi, reffo, coslim = (D[D_HALF], D[D_DEPTH], D[D_ANGLE],
                                                 D[D_REFFI], D[D_REFFO], D[D_COSLIM])
    return (Z, rb, ri, ro, cr, ki, ko, kc, kg, mb, ib, mi, mo, mc, ic, fr, grav, kh, ch, dfac,
            v0min, mumax, knee, umin, cdrag, cspin, rm, cp, cg, ccage, c1, s1, sq, hmin, hon, bci,
            bco, bmin, hci, hco, pci, pco, eta0, alpha, fmin, bar_ratio, k3i, k3o, ufac, dkind,
            dhalf, ddepth, dang, reffi, reffo, coslim)


@njit(cache=True, nogil=True, error_model='numpy', fastmath=_FASTMATH)
def multibody_run(n_steps, dt, omega, g0, rec_every, rec_base, S, B, V0, P, D,
                  acc, rec_wc, rec_fmax, rec_spin, rec_xi):
    """Integrate the planar multi-body bearing (seed Eqs. 1-10) for ``n_steps`` steps.

    Parameters
    ----------
    n_steps : int
        Steps to take.
    dt : float
        Step [s].
    omega : ndarray (n_steps,)
        Shaft (inner ring) speed at the middle of each step [rad/s].
    g0 : int
        Global index of the first step (states are recorded where ``(g0 + k) % rec_every == 0``,
        into row ``(g0 + k) // rec_every - rec_base``).
    S : ndarray (S_LEN,)
        Ring and cage state [m, m/s, rad, rad/s], updated in place.
    B : ndarray (Z, B_LEN)
        Ball states x, y, vx, vy [m, m/s], rotation [rad], spin [rad/s], in place, and the
        ball's radius excess over the nominal one [m] (constant).
    V0 : ndarray (Z, C_LEN)
        Per-ball contact state, in place: impact velocities of the open inner / outer /
        pocket contacts [m/s] (0 = no contact), the ``delta_dot_0`` of seed Eq. 1; the
        traction coefficients carried by the inner / outer films [-]; their traction-law
        scales s [-] (0 = to be evaluated).
    P, D : ndarray
        Parameters (P_* indices) and defect (D_* indices), SI units.
    acc : ndarray (n_steps, 2)
        Out: outer-ring acceleration of each step [m/s^2] (exact step mean).
    rec_wc, rec_fmax, rec_spin, rec_xi : ndarray
        Out: cage speed [rad/s], largest ball-race normal force [N], ball spins [rad/s],
        inner-ring position [m] at the recorded steps.

    Returns
    -------
    int
        0 = ok, 1 = non-finite or runaway state (the caller raises ModelDivergedError).
    """
    (Z, rb, ri, ro, cr, ki, ko, kc, kg, mb, ib, mi, mo, mc, ic, fr, grav, kh, ch, dfac, v0min,
     mumax, knee, umin, cdrag, cspin, rm, cp, cg, ccage, c1, s1, sq, hmin, hon, bci, bco, bmin,
     hci, hco, pci, pco, eta0, alpha, fmin, bar_ratio, k3i, k3o, ufac, dkind, dhalf, ddepth, dang,
     reffi, reffo, coslim) = \
        _multibody_parameters(P, D, omega[0], S[S_WC])
    for k in range(n_steps):
        wi = omega[k]
        xi, yi, vxi, vyi, thi = S[S_XI], S[S_YI], S[S_VXI], S[S_VYI], S[S_THI]
        xo, yo, vxo, vyo = S[S_XO], S[S_YO], S[S_VXO], S[S_VYO]
        xc, yc, vxc, vyc, thc, wc = S[S_XC], S[S_YC], S[S_VXC], S[S_VYC], S[S_THC], S[S_WC]
        # film entrainment speed (mean surface speed of the rolling contacts) this step
        upd = (g0 + k) % KNEE_EVERY == 0
        ufac = (abs(wi - wc) * ri + umin) ** -0.33 if upd else ufac
        fxi = 0.0
        fyi = -fr - mi * grav
        fxo = -kh * xo - ch * vxo
        fyo = -kh * yo - ch * vyo - mo * grav
        fxc = 0.0
        fyc = -mc * grav
        tc = -ccage * wc
        udx = 0.0
        udy = 0.0
        if dkind == 1:
            udx, udy = math.cos(dang), math.sin(dang)
        elif dkind == 2:
            udx, udy = math.cos(dang + thi), math.sin(dang + thi)
        elif dkind == 3:
            udx, udy = math.cos(dang + B[0, B_PHI]), math.sin(dang + B[0, B_PHI])
        cj, sj = math.cos(thc), math.sin(thc)
        fmax = 0.0
        for j in range(Z):
            bx, by, bvx, bvy, bw = B[j, B_X], B[j, B_Y], B[j, B_VX], B[j, B_VY], B[j, B_W]
            # ---- ball - inner race
            dx = bx - xi
            dy = by - yi
            rho = math.sqrt(dx * dx + dy * dy)
            irho = 1.0 / rho
            nx = dx * irho
            ny = dy * irho
            tx = -ny
            ty = nx
            depth = 0.0
            if dkind >= 2:
                # contact half-width along the rolling direction from the undamaged approach
                bw_c = bci * k3i * math.sqrt(max(ri + rb + B[j, B_DR] - rho, 0.0))
                if dkind == 2 and nx * udx + ny * udy > coslim:
                    depth = contact_drop(_arc(nx, ny, udx, udy, ri), dhalf, ddepth, reffi, bw_c)
                elif dkind == 3 and j == 0 and -(nx * udx + ny * udy) > coslim:
                    depth = contact_drop(_arc(-nx, -ny, udx, udy, rb), dhalf, ddepth, reffi, bw_c)
            rvx = bvx - vxi
            rvy = bvy - vyi
            vt = rvx * tx + rvy * ty
            di = ri + rb + B[j, B_DR] - rho - depth
            ci = 0.0
            fni = 0.0
            fti = 0.0
            gi = 0.0
            if di > 0.0:
                ddot = -(rvx * nx + rvy * ny)
                if V0[j, 0] == 0.0:
                    V0[j, 0] = max(abs(ddot), v0min)
                sqi = math.sqrt(di)
                fhz = ki * di * sqi
                fni = fhz * (1.0 + dfac * ddot / V0[j, 0])
                if fni < 0.0:
                    fni = 0.0
                else:
                    ci = fhz * dfac / V0[j, 0]
                us = vt - bw * rb - wi * (rho - rb)
                ur = 0.5 * (abs(bw * rb) + abs(wi * (rho - rb) - vt)) + umin
                q3 = k3i * sqi + fmin     # Q^(1/3) of the elastic (Hertz) force
                if upd or V0[j, C_SI] == 0.0:
                    V0[j, C_SI] = traction_knee(knee, mumax, q3, ufac, hci, pci, eta0, alpha)
                lam = traction_relaxation_weight(dt, bci * q3 + bmin, ur)
                fti, gi = film_traction(us, ur, fni, V0[j, C_MUI], V0[j, C_SI], mumax, lam)
            else:
                V0[j, 0] = 0.0
                V0[j, C_MUI] = 0.0
                V0[j, C_SI] = 0.0
            # squeeze film of the lubricant (Reynolds, sphere on plane), approach only
            fsi = 0.0
            if di > -hon:
                ddot = -(rvx * nx + rvy * ny)
                if ddot > 0.0:
                    csq = sq / max(-di, hmin)
                    fsi = csq * ddot
                    ci += csq
            # ---- ball - outer race
            ex = bx - xo
            ey = by - yo
            rho_o = math.sqrt(ex * ex + ey * ey)
            irho = 1.0 / rho_o
            mx = ex * irho
            my = ey * irho
            qx = -my
            qy = mx
            depth = 0.0
            if dkind == 1 or dkind == 3:
                bw_c = bco * k3o * math.sqrt(max(rho_o + rb + B[j, B_DR] - ro - cr, 0.0))
                if dkind == 1 and mx * udx + my * udy > coslim:
                    depth = contact_drop(_arc(mx, my, udx, udy, ro), dhalf, ddepth, reffo, bw_c)
                elif dkind == 3 and j == 0 and mx * udx + my * udy > coslim:
                    depth = contact_drop(_arc(mx, my, udx, udy, rb), dhalf, ddepth, reffo, bw_c)
            wvx = bvx - vxo
            wvy = bvy - vyo
            wt = wvx * qx + wvy * qy
            do = rho_o + rb + B[j, B_DR] - ro - cr - depth
            co = 0.0
            fno = 0.0
            fto = 0.0
            go = 0.0
            if do > 0.0:
                ddot = wvx * mx + wvy * my
                if V0[j, 1] == 0.0:
                    V0[j, 1] = max(abs(ddot), v0min)
                sqo = math.sqrt(do)
                fhz = ko * do * sqo
                fno = fhz * (1.0 + dfac * ddot / V0[j, 1])
                if fno < 0.0:
                    fno = 0.0
                else:
                    co = fhz * dfac / V0[j, 1]
                us = wt + bw * rb
                ur = 0.5 * (abs(bw * rb) + abs(wt)) + umin
                q3 = k3o * sqo + fmin     # Q^(1/3) of the elastic (Hertz) force
                if upd or V0[j, C_SO] == 0.0:
                    V0[j, C_SO] = traction_knee(knee, mumax, q3, ufac, hco, pco, eta0, alpha)
                lam = traction_relaxation_weight(dt, bco * q3 + bmin, ur)
                fto, go = film_traction(us, ur, fno, V0[j, C_MUO], V0[j, C_SO], mumax, lam)
            else:
                V0[j, 1] = 0.0
                V0[j, C_MUO] = 0.0
                V0[j, C_SO] = 0.0
            fso = 0.0
            if do > -hon:
                ddot = wvx * mx + wvy * my
                if ddot > 0.0:
                    csq = sq / max(-do, hmin)
                    fso = csq * ddot
                    co += csq
            # ---- ball - cage pocket j: Hertz on the pocket faces (normal = pitch tangent
            # t_c), plus the squeeze film of the oil in the pocket on approach
            pcx = xc + rm * cj
            pcy = yc + rm * sj
            e = (bx - pcx) * (-sj) + (by - pcy) * cj
            relv = (bvx - vxc + wc * rm * sj) * (-sj) + (bvy - vyc - wc * rm * cj) * cj
            sg = 1.0 if e > 0.0 else -1.0
            ddot = sg * relv                   # approach speed to the face on e's side
            fc = 0.0
            if abs(e) > cp:
                dcp = abs(e) - cp
                if V0[j, 2] == 0.0:
                    V0[j, 2] = max(abs(ddot), v0min)
                fc = hertz_damped_force(series_hertz_deflection(dcp, bar_ratio), ddot, kc,
                                        V0[j, 2], dfac)
            else:
                V0[j, 2] = 0.0
            if ddot > 0.0 and abs(e) > cp - hon:
                fc += sq * ddot / max(cp - abs(e), hmin)
            # on the ball -sg*fc*t_c, on the cage +sg*fc*t_c (t_c = (-sj, cj))
            fcx = sg * fc * sj
            fcy = -sg * fc * cj
            fxc -= fcx
            fyc -= fcy
            tc += rm * sg * fc
            # ---- ball dynamics: normal explicit, tangential + spin implicit in traction
            fbx = (fni + fsi) * nx + fti * tx - (fno + fso) * mx + fto * qx + fcx - cdrag * bvx
            fby = (fni + fsi) * ny + fti * ty - (fno + fso) * my + fto * qy + fcy - cdrag * bvy \
                - mb * grav
            tb = -rb * fti + rb * fto - cspin * bw
            ft = fbx * tx + fby * ty
            fn = fbx * nx + fby * ny
            a11 = mb + dt * (gi + go)
            a12 = dt * rb * (go - gi)
            a22 = ib + dt * rb * rb * (gi + go)
            b1 = dt * ft
            b2 = dt * tb
            idet = 1.0 / (a11 * a22 - a12 * a12)
            dvt = (b1 * a22 - a12 * b2) * idet
            dw = (a11 * b2 - a12 * b1) * idet
            # contact damping (seed Eq. 1 and squeeze film) implicit along the normal:
            # it grows with the force and would limit an explicit step
            dvn = dt * fn / (mb + dt * (ci + co))
            bvx += dvn * nx + dvt * tx
            bvy += dvn * ny + dvt * ty
            bw += dw
            fti -= gi * (dvt - rb * dw)
            fto -= go * (dvt + rb * dw)
            if fni > 0.0:
                V0[j, C_MUI] = fti / fni
            if fno > 0.0:
                V0[j, C_MUO] = fto / fno
            fsi -= ci * dvn
            fso += co * dvn
            fxi -= (fni + fsi) * nx + fti * tx
            fyi -= (fni + fsi) * ny + fti * ty
            fxo += (fno + fso) * mx - fto * qx
            fyo += (fno + fso) * my - fto * qy
            B[j, B_VX] = bvx
            B[j, B_VY] = bvy
            B[j, B_W] = bw
            B[j, B_X] = bx + dt * bvx
            B[j, B_Y] = by + dt * bvy
            B[j, B_PHI] += dt * bw
            if fni > fmax:
                fmax = fni
            if fno > fmax:
                fmax = fno
            # next pocket angle
            cj, sj = cj * c1 - sj * s1, sj * c1 + cj * s1
        # ---- cage - outer ring guidance: nonlinear spring between centres
        gx = xc - xo
        gy = yc - yo
        dgc = math.sqrt(gx * gx + gy * gy)
        if dgc > cg:
            pen = dgc - cg
            pdot = ((vxc - vxo) * gx + (vyc - vyo) * gy) / dgc
            fg = hertz_damped_force(pen, pdot, kg, v0min, dfac)
            fxc -= fg * gx / dgc
            fyc -= fg * gy / dgc
            fxo += fg * gx / dgc
            fyo += fg * gy / dgc
        # ---- rings (explicit), then the cage
        vxi, vyi, vxo, vyo = step_rings(S, acc, k, dt, mi, mo, fxi, fyi, fxo, fyo,
                                        xi, yi, thi, wi, vxi, vyi, xo, yo, vxo, vyo)
        vxc += dt * fxc / mc
        vyc += dt * fyc / mc
        wc += dt * tc / ic
        S[S_VXC] = vxc
        S[S_VYC] = vyc
        S[S_XC] = xc + dt * vxc
        S[S_YC] = yc + dt * vyc
        S[S_WC] = wc
        S[S_THC] = thc + dt * wc
        if (g0 + k) % rec_every == 0:
            r = (g0 + k) // rec_every - rec_base
            rec_wc[r] = wc
            rec_fmax[r] = fmax
            for j in range(Z):
                rec_spin[r, j] = B[j, B_W]
            rec_xi[r, 0] = S[S_XI]
            rec_xi[r, 1] = S[S_YI]
            chk = S[S_XI] + S[S_YI] + S[S_XO] + S[S_YO] + wc + S[S_XC] + S[S_YC]
            for j in range(Z):
                chk += B[j, B_X] + B[j, B_Y] + B[j, B_W]
            if not math.isfinite(chk) or abs(S[S_XI]) + abs(S[S_YI]) > 1e-3:
                return 1
            for j in range(Z):
                if math.hypot(B[j, B_X] - S[S_XO], B[j, B_Y] - S[S_YO]) > ro:
                    return 1
    return 0


@njit(cache=True, nogil=True, error_model='numpy', fastmath=_FASTMATH)
def multibody_run_fast(n_steps, dt, omega, g0, rec_every, rec_base, S, B, V0, P, D,
                       acc, rec_wc, rec_fmax, rec_spin, rec_xi, knee_every,
                       defect_substeps):
    """Integrate the multi-body bearing like :func:`multibody_run`, with the fast integrator.

    Same physics and arguments (plus ``knee_every``); the reference's semi-implicit Euler, plus

    (a) the part of a ball's normal contact stiffness (inner + outer Hertz tangent) beyond
        ``m_b (FAST_OMEGA_DT / dt)^2`` is integrated implicitly (linearised backward Euler on
        the ball's normal velocity relative to the rings), so a step that no longer resolves
        the ball contact mode (30-60 kHz) stays stable, while the balls whose mode it resolves
        keep the reference's explicit, non-dissipative treatment;
    (b) the traction film lag and the ball's tangential/spin response by the theta-method
        with theta = 1/2 (trapezoidal: second order, no numerical damping of the ~5-7 kHz
        ball-on-film mode, which the reference's backward Euler damps by ~omega dt / 2);
        theta rises towards 1 where the step exceeds the film's relaxation time.

    The step's cost is each ball's chain of dependent square roots and divisions, not their
    number: so the balls' race geometry and relative speeds come first, in three short loops
    of their own (on the transposed ball states; the compiler vectorises the pocket loop
    across the balls, and the CPU overlaps the others' independent chains), then the cage
    pocket forces (start-of-step state only) in a fourth; the film step
    takes one division (:func:`film_step_fast`); and the scheduled refresh of the light-load
    traction scale is computed after the ball's film step and used from the next step on (an
    onset still gets its own scale first).

    See docs/model.md (Numerics, Performance) for what was measured and rejected.

    It is a separate loop, not a flag of :func:`multibody_run`, so that the reference stays
    bit-identical: a run-time flag in the shared loop changed the reference's floating-point
    results (fast-math reassociation), which the chaotic healthy cage dynamics amplify.

    Parameters
    ----------
    (as :func:`multibody_run`)
    knee_every : int
        The light-load traction scale is re-evaluated every ``knee_every`` steps.
    defect_substeps : int
        A step in which a ball is over the defect (race spall, or ball 0's spall facing a
        race, within the window ``D_COSLIM``) is taken as this many substeps ``dt /
        defect_substeps`` (multirate: the impact at the spall edges needs the shorter step,
        the rest of the revolution does not); the decision uses the previous step's state.
        The velocity kick at a change of step is the mean of the two steps (leapfrog, i.e.
        velocity Verlet); the flag is carried in ``S[S_NEAR]`` from call to call. The
        recorded acceleration is the outer ring's velocity change between the step's ends /
        ``dt`` (half of the end forces' kicks), so that a change of step does not shift the
        sample's time (leapfrog's half-step velocities moved by ``dt / 4`` inside a window
        of substeps, a line at the window's rate in the low band): the sample of step k
        needs step k + 1's first force, so ``acc[k]`` holds step k - 1: the mean acceleration
        over [t_k - dt, t_k], half a step before the reference's instantaneous sample at t_k
        (not compensated; ``S[S_AXP]``, ``S[S_AYP]`` carry the part from call to call).

    Returns
    -------
    int
        0 = ok, 1 = non-finite or runaway state (the caller raises ModelDivergedError).
    """
    # the balls' states transposed (one row per state, one column per ball) for the kernel,
    # so that the per-ball loops read and write them contiguously (vectorised geometry)
    Bt = np.ascontiguousarray(B.T)
    status = _multibody_fast_steps(n_steps, dt, omega, g0, rec_every, rec_base, S, Bt, V0, P, D,
                                   acc, rec_wc, rec_fmax, rec_spin, rec_xi, knee_every,
                                   defect_substeps)
    for j in range(B.shape[0]):
        for c in range(B.shape[1]):
            B[j, c] = Bt[c, j]
    return status


@njit(cache=True, nogil=True, error_model='numpy', fastmath=_FASTMATH)
def _multibody_fast_steps(n_steps, dt, omega, g0, rec_every, rec_base, S, Bt, V0, P, D,
                          acc, rec_wc, rec_fmax, rec_spin, rec_xi, knee_every, defect_substeps):
    """The steps of :func:`multibody_run_fast`, on the transposed ball states ``Bt``."""
    (Z, rb, ri, ro, cr, ki, ko, kc, kg, mb, ib, mi, mo, mc, ic, fr, grav, kh, ch, dfac, v0min,
     mumax, knee, umin, cdrag, cspin, rm, cp, cg, ccage, c1, s1, sq, hmin, hon, bci, bco, bmin,
     hci, hco, pci, pco, eta0, alpha, fmin, bar_ratio, k3i, k3o, ufac, dkind, dhalf, ddepth, dang,
     reffi, reffo, coslim) = \
        _multibody_parameters(P, D, omega[0], S[S_WC])
    near = S[S_NEAR] != 0.0     # a ball over the defect in the last step: take it in substeps
    h = dt / defect_substeps if near else dt     # the last (sub)step
    th_i = 1.0      # theta of the inner / outer film step (fast: 1/2 .. 1; reference: 1)
    th_o = 1.0
    ith_i = 1.0
    ith_o = 1.0
    G = np.empty((G_LEN, Z))    # per-ball race geometry of the (sub)step (see below)
    pocket_c = np.empty(Z)      # cos, sin of pocket j's angle from pocket 0's
    pocket_s = np.empty(Z)
    pocket_c[0], pocket_s[0] = 1.0, 0.0
    for j in range(1, Z):
        pocket_c[j] = pocket_c[j - 1] * c1 - pocket_s[j - 1] * s1
        pocket_s[j] = pocket_s[j - 1] * c1 + pocket_c[j - 1] * s1
    for k in range(n_steps):
        wi = omega[k]
        nsub = defect_substeps if near else 1
        h_prev = h
        h = dt / nsub
        # fast: normal stiffness the explicit (sub)step resolves
        kcrit = mb * (FAST_OMEGA_DT / h) ** 2
        near_next = False
        fmax = 0.0
        axs = 0.0
        ays = 0.0
        for sub in range(nsub):
            # velocity kick: the mean of this and the previous (sub)step (leapfrog with a
            # change of step); positions drift by h
            w = 0.5 * (h_prev + h) if sub == 0 else h
            xi, yi, vxi, vyi, thi = S[S_XI], S[S_YI], S[S_VXI], S[S_VYI], S[S_THI]
            xo, yo, vxo, vyo = S[S_XO], S[S_YO], S[S_VXO], S[S_VYO]
            xc, yc, vxc, vyc, thc, wc = S[S_XC], S[S_YC], S[S_VXC], S[S_VYC], S[S_THC], S[S_WC]
            # film entrainment speed (mean surface speed of the rolling contacts) this step
            upd = sub == 0 and (g0 + k) % knee_every == 0
            ufac = (abs(wi - wc) * ri + umin) ** -0.33 if upd else ufac
            fxi = 0.0
            fyi = -fr - mi * grav
            fxo = -kh * xo - ch * vxo
            fyo = -kh * yo - ch * vyo - mo * grav
            fxc = 0.0
            fyc = -mc * grav
            tc = -ccage * wc
            udx = 0.0
            udy = 0.0
            if dkind == 1:
                udx, udy = math.cos(dang), math.sin(dang)
            elif dkind == 2:
                udx, udy = math.cos(dang + thi), math.sin(dang + thi)
            elif dkind == 3:
                udx, udy = math.cos(dang + Bt[B_PHI, 0]), math.sin(dang + Bt[B_PHI, 0])
            # the balls' race geometry first, in a loop of its own: its square roots and
            # divisions are independent from ball to ball and overlap there, instead of
            # heading each ball's chain of dependent operations in the loop below
            c0, s0 = math.cos(thc), math.sin(thc)
            for j in range(Z):
                bx, by, bvx, bvy, bw = Bt[B_X, j], Bt[B_Y, j], Bt[B_VX, j], Bt[B_VY, j], Bt[B_W, j]
                dx = bx - xi
                dy = by - yi
                rho = math.sqrt(dx * dx + dy * dy)
                irho = 1.0 / rho
                nx = dx * irho
                ny = dy * irho
                di = ri + rb + Bt[B_DR, j] - rho
                rvx = bvx - vxi
                rvy = bvy - vyi
                vt = rvy * nx - rvx * ny
                G[G_NX, j] = nx
                G[G_NY, j] = ny
                G[G_DI, j] = di
                G[G_SQI, j] = math.sqrt(max(di, 0.0))
                G[G_DDI, j] = -(rvx * nx + rvy * ny)
                G[G_USI, j] = vt - bw * rb - wi * (rho - rb)
                G[G_URI, j] = 0.5 * (abs(bw * rb) + abs(wi * (rho - rb) - vt)) + umin
            for j in range(Z):
                bx, by, bvx, bvy, bw = Bt[B_X, j], Bt[B_Y, j], Bt[B_VX, j], Bt[B_VY, j], Bt[B_W, j]
                ex = bx - xo
                ey = by - yo
                rho_o = math.sqrt(ex * ex + ey * ey)
                irho = 1.0 / rho_o
                mx = ex * irho
                my = ey * irho
                do = rho_o + rb + Bt[B_DR, j] - ro - cr
                wvx = bvx - vxo
                wvy = bvy - vyo
                wt = wvy * mx - wvx * my
                G[G_MX, j] = mx
                G[G_MY, j] = my
                G[G_DO, j] = do
                G[G_SQO, j] = math.sqrt(max(do, 0.0))
                G[G_DDO, j] = wvx * mx + wvy * my
                G[G_USO, j] = wt + bw * rb
                G[G_URO, j] = 0.5 * (abs(bw * rb) + abs(wt)) + umin
            for j in range(Z):
                bx, by, bvx, bvy = Bt[B_X, j], Bt[B_Y, j], Bt[B_VX, j], Bt[B_VY, j]
                # cage pocket j: the ball's offset e from the pocket centre along the pitch
                # tangent t_c = (-sj, cj), and its speed along it relative to the pocket
                cj = c0 * pocket_c[j] - s0 * pocket_s[j]
                sj = s0 * pocket_c[j] + c0 * pocket_s[j]
                G[G_CJ, j] = cj
                G[G_SJ, j] = sj
                G[G_E, j] = (bx - xc - rm * cj) * (-sj) + (by - yc - rm * sj) * cj
                G[G_RELV, j] = (bvx - vxc + wc * rm * sj) * (-sj) + (bvy - vyc - wc * rm * cj) * cj
            for j in range(Z):
                # ---- ball - cage pocket j: Hertz on the pocket faces (normal = pitch tangent
                # t_c), plus the squeeze film of the oil in the pocket on approach; it needs
                # only the step's start state, so its chain (the series Newton) runs in a
                # loop of its own too, overlapping from ball to ball
                cj = G[G_CJ, j]
                sj = G[G_SJ, j]
                e = G[G_E, j]
                relv = G[G_RELV, j]
                sg = 1.0 if e > 0.0 else -1.0
                ddot = sg * relv                   # approach speed to the face on e's side
                fc = 0.0
                if abs(e) > cp:
                    dcp = abs(e) - cp
                    if V0[j, 2] == 0.0:
                        V0[j, 2] = max(abs(ddot), v0min)
                    xp = series_hertz_deflection_from(dcp, bar_ratio, V0[j, C_XP])
                    V0[j, C_XP] = xp
                    fc = hertz_damped_force(xp, ddot, kc, V0[j, 2], dfac)
                else:
                    V0[j, 2] = 0.0
                    V0[j, C_XP] = 0.0
                if ddot > 0.0 and abs(e) > cp - hon:
                    fc += sq * ddot / max(cp - abs(e), hmin)
                # on the ball -sg*fc*t_c, on the cage +sg*fc*t_c (t_c = (-sj, cj))
                fcx = sg * fc * sj
                fcy = -sg * fc * cj
                G[G_FCX, j] = fcx
                G[G_FCY, j] = fcy
                fxc -= fcx
                fyc -= fcy
                tc += rm * sg * fc
            for j in range(Z):
                bx, by, bvx, bvy, bw = Bt[B_X, j], Bt[B_Y, j], Bt[B_VX, j], Bt[B_VY, j], Bt[B_W, j]
                # ---- ball - inner race
                nx = G[G_NX, j]
                ny = G[G_NY, j]
                tx = -ny
                ty = nx
                depth = 0.0
                if dkind == 2 and nx * udx + ny * udy > coslim:
                    depth = contact_drop(_arc(nx, ny, udx, udy, ri), dhalf, ddepth, reffi,
                                         bci * k3i * G[G_SQI, j])
                    on = True
                elif dkind == 3 and j == 0 and -(nx * udx + ny * udy) > coslim:
                    depth = contact_drop(_arc(-nx, -ny, udx, udy, rb), dhalf, ddepth, reffi,
                                         bci * k3i * G[G_SQI, j])
                    on = True
                else:
                    on = False
                di = G[G_DI, j]
                sqi = G[G_SQI, j]
                if on:
                    di -= depth
                    sqi = math.sqrt(max(di, 0.0))
                if on and di + depth > -ddepth:
                    near_next = True
                ci = 0.0
                kti = 0.0
                fni = 0.0
                fti = 0.0
                gi = 0.0
                mui = 0.0
                if di > 0.0:
                    ddot = G[G_DDI, j]
                    if V0[j, 0] == 0.0:
                        V0[j, 0] = max(abs(ddot), v0min)
                    fhz = ki * di * sqi
                    idd0 = dfac / V0[j, 0]
                    fac = 1.0 + idd0 * ddot
                    fni = fhz * fac
                    if fni < 0.0:
                        fni = 0.0
                    else:
                        ci = fhz * idd0
                        kti = 1.5 * ki * sqi * fac        # tangent stiffness d f / d delta [N/m]
                    us = G[G_USI, j]
                    ur = G[G_URI, j]
                    q3 = k3i * sqi + fmin     # Q^(1/3) of the elastic (Hertz) force
                    if V0[j, C_SI] == 0.0:     # onset: this step's scale
                        V0[j, C_SI] = traction_knee(knee, mumax, q3, ufac, hci, pci, eta0, alpha)
                    th_i, ith_i, mui, gi = film_step_fast(h, bci * q3 + bmin, us, ur,
                                                           V0[j, C_MUI], V0[j, C_SI], mumax)
                    if upd:     # refreshed scale from the next step on (off this step's chain)
                        V0[j, C_SI] = traction_knee(knee, mumax, q3, ufac, hci, pci, eta0, alpha)
                    gi *= th_i      # per newton, at the theta point
                    fti = mui * fni
                else:
                    V0[j, 0] = 0.0
                    V0[j, C_MUI] = 0.0
                    V0[j, C_SI] = 0.0
                # squeeze film of the lubricant (Reynolds, sphere on plane), approach only
                fsi = 0.0
                if di > -hon:
                    ddot = G[G_DDI, j]
                    if ddot > 0.0:
                        csq = sq / max(-di, hmin)
                        fsi = csq * ddot
                        ci += csq
                # ---- ball - outer race
                mx = G[G_MX, j]
                my = G[G_MY, j]
                qx = -my
                qy = mx
                depth = 0.0
                if dkind == 1 and mx * udx + my * udy > coslim:
                    depth = contact_drop(_arc(mx, my, udx, udy, ro), dhalf, ddepth, reffo,
                                         bco * k3o * G[G_SQO, j])
                    on = True
                elif dkind == 3 and j == 0 and mx * udx + my * udy > coslim:
                    depth = contact_drop(_arc(mx, my, udx, udy, rb), dhalf, ddepth, reffo,
                                         bco * k3o * G[G_SQO, j])
                    on = True
                else:
                    on = False
                do = G[G_DO, j]
                sqo = G[G_SQO, j]
                if on:
                    do -= depth
                    sqo = math.sqrt(max(do, 0.0))
                if on and do + depth > -ddepth:
                    near_next = True
                co = 0.0
                kto = 0.0
                fno = 0.0
                fto = 0.0
                go = 0.0
                muo = 0.0
                if do > 0.0:
                    ddot = G[G_DDO, j]
                    if V0[j, 1] == 0.0:
                        V0[j, 1] = max(abs(ddot), v0min)
                    fhz = ko * do * sqo
                    idd0 = dfac / V0[j, 1]
                    fac = 1.0 + idd0 * ddot
                    fno = fhz * fac
                    if fno < 0.0:
                        fno = 0.0
                    else:
                        co = fhz * idd0
                        kto = 1.5 * ko * sqo * fac
                    us = G[G_USO, j]
                    ur = G[G_URO, j]
                    q3 = k3o * sqo + fmin     # Q^(1/3) of the elastic (Hertz) force
                    if V0[j, C_SO] == 0.0:     # onset: this step's scale
                        V0[j, C_SO] = traction_knee(knee, mumax, q3, ufac, hco, pco, eta0, alpha)
                    th_o, ith_o, muo, go = film_step_fast(h, bco * q3 + bmin, us, ur,
                                                           V0[j, C_MUO], V0[j, C_SO], mumax)
                    if upd:     # refreshed scale from the next step on (off this step's chain)
                        V0[j, C_SO] = traction_knee(knee, mumax, q3, ufac, hco, pco, eta0, alpha)
                    go *= th_o      # per newton, at the theta point
                    fto = muo * fno
                else:
                    V0[j, 1] = 0.0
                    V0[j, C_MUO] = 0.0
                    V0[j, C_SO] = 0.0
                fso = 0.0
                if do > -hon:
                    ddot = G[G_DDO, j]
                    if ddot > 0.0:
                        csq = sq / max(-do, hmin)
                        fso = csq * ddot
                        co += csq
                fcx = G[G_FCX, j]
                fcy = G[G_FCY, j]
                # ---- ball dynamics: normal explicit, tangential + spin implicit in traction
                fbx = (fni + fsi) * nx + fti * tx - (fno + fso) * mx + fto * qx + fcx - cdrag * bvx
                fby = (fni + fsi) * ny + fti * ty - (fno + fso) * my + fto * qy + fcy \
                    - cdrag * bvy - mb * grav
                tb = -rb * fti + rb * fto - cspin * bw
                ft = fbx * tx + fby * ty
                fn = fbx * nx + fby * ny
                gni = gi * fni          # traction slopes d f_T / d u_s [N s/m]
                gno = go * fno
                a11 = mb + w * (gni + gno)
                a12 = w * rb * (gno - gni)
                a22 = ib + w * rb * rb * (gni + gno)
                b1 = w * ft
                b2 = w * tb
                idet = 1.0 / (a11 * a22 - a12 * a12)
                dvt = (b1 * a22 - a12 * b2) * idet
                dw = (a11 * b2 - a12 * b1) * idet
                # contact damping (seed Eq. 1 and squeeze film) implicit along the normal:
                # it grows with the force and would limit an explicit step
                if kti + kto > kcrit:
                    # the stiffness the step does not resolve, implicit (linearised backward
                    # Euler on the ball's normal velocity relative to the rings' motion); the
                    # rings get the reaction of that correction (split by the two contacts'
                    # stiffnesses): without it momentum leaked at every change of kimp, a
                    # low-frequency line at the ball-pass rate growing with the step
                    kimp = kti + kto - kcrit
                    vbn = bvx * nx + bvy * ny
                    vrn = (kti * (vxi * nx + vyi * ny) + kto * (vxo * nx + vyo * ny)) / (kti + kto)
                    dvn = w * (fn - h * kimp * (vbn - vrn)) / (mb + w * (ci + co) + w * h * kimp)
                    fcor = -h * kimp * (vbn + dvn - vrn)
                    fci = fcor * kti / (kti + kto)
                    fco = fcor - fci
                    fxi -= fci * nx
                    fyi -= fci * ny
                    fxo -= fco * nx
                    fyo -= fco * ny
                else:
                    dvn = w * fn / (mb + w * (ci + co))
                bvx += dvn * nx + dvt * tx
                bvy += dvn * ny + dvt * ty
                bw += dw
                mui -= gi * (dvt - rb * dw)
                muo -= go * (dvt + rb * dw)
                fti = mui * fni
                fto = muo * fno
                # carried film coefficients: theta-method
                # mu_new = mu_old + (mu_theta - mu_old) / theta
                if fni > 0.0:
                    V0[j, C_MUI] += (mui - V0[j, C_MUI]) * ith_i
                if fno > 0.0:
                    V0[j, C_MUO] += (muo - V0[j, C_MUO]) * ith_o
                fsi -= ci * dvn
                fso += co * dvn
                fxi -= (fni + fsi) * nx + fti * tx
                fyi -= (fni + fsi) * ny + fti * ty
                fxo += (fno + fso) * mx - fto * qx
                fyo += (fno + fso) * my - fto * qy
                Bt[B_VX, j] = bvx
                Bt[B_VY, j] = bvy
                Bt[B_W, j] = bw
                Bt[B_X, j] = bx + h * bvx
                Bt[B_Y, j] = by + h * bvy
                Bt[B_PHI, j] += h * bw
                if fni > fmax:
                    fmax = fni
                if fno > fmax:
                    fmax = fno
            # ---- cage - outer ring guidance: nonlinear spring between centres
            gx = xc - xo
            gy = yc - yo
            dgc = math.sqrt(gx * gx + gy * gy)
            if dgc > cg:
                pen = dgc - cg
                pdot = ((vxc - vxo) * gx + (vyc - vyo) * gy) / dgc
                fg = hertz_damped_force(pen, pdot, kg, v0min, dfac)
                fxc -= fg * gx / dgc
                fyc -= fg * gy / dgc
                fxo += fg * gx / dgc
                fyo += fg * gy / dgc
            # ---- rings (explicit), then the cage
            vxi, vyi, vxo, vyo = step_rings_kick_drift(S, w, h, mi, mo, fxi, fyi, fxo, fyo,
                                                       xi, yi, thi, wi, vxi, vyi, xo, yo, vxo, vyo)
            # recorded acceleration: the outer ring's velocity change over the step at the
            # step's ends (velocity Verlet: h/2 of the forces at both ends, h between);
            # the end's half kick is the next step's first force, so the sample of step k
            # is written at step k + 1 (centred half a step before t_k + 1)
            if sub == 0:
                acc[k, 0] = (S[S_AXP] + 0.5 * h_prev * fxo / mo) / dt
                acc[k, 1] = (S[S_AYP] + 0.5 * h_prev * fyo / mo) / dt
                axs = 0.5 * h * fxo / mo
                ays = 0.5 * h * fyo / mo
            else:
                axs += h * fxo / mo
                ays += h * fyo / mo
            vxc += w * fxc / mc
            vyc += w * fyc / mc
            wc += w * tc / ic
            S[S_VXC] = vxc
            S[S_VYC] = vyc
            S[S_XC] = xc + h * vxc
            S[S_YC] = yc + h * vyc
            S[S_WC] = wc
            S[S_THC] = thc + h * wc
        near = near_next
        S[S_NEAR] = 1.0 if near else 0.0
        S[S_AXP] = axs
        S[S_AYP] = ays
        if (g0 + k) % rec_every == 0:
            r = (g0 + k) // rec_every - rec_base
            rec_wc[r] = wc
            rec_fmax[r] = fmax
            for j in range(Z):
                rec_spin[r, j] = Bt[B_W, j]
            rec_xi[r, 0] = S[S_XI]
            rec_xi[r, 1] = S[S_YI]
            chk = S[S_XI] + S[S_YI] + S[S_XO] + S[S_YO] + wc + S[S_XC] + S[S_YC]
            for j in range(Z):
                chk += Bt[B_X, j] + Bt[B_Y, j] + Bt[B_W, j]
            if not math.isfinite(chk) or abs(S[S_XI]) + abs(S[S_YI]) > 1e-3:
                return 1
            for j in range(Z):
                if math.hypot(Bt[B_X, j] - S[S_XO], Bt[B_Y, j] - S[S_YO]) > ro:
                    return 1
    return 0


@njit(cache=True, nogil=True, error_model='numpy', fastmath=_FASTMATH)
def reduced_run(n_steps, dt, omega, g0, rec_every, rec_base, S, V0, P, D,
                acc, rec_wc, rec_fmax, rec_xi):
    """Massless quasi-static balls (Sawalhi & Randall 2008): rings dynamic, cage kinematic.

    Each ball is the Hertz contact pair in series (``P[P_KTOT]``) between the rings, with
    the seed's Eq. 1 damping and the spall depth function; the cage turns at
    ``(1 - P[P_SLIP]) * FTF * omega``. Arguments as :func:`multibody_run` (``V0`` is (Z,));
    ``S[S_THC]`` is the cage angle, ``S[S_XC]`` holds ball 0's rotation angle [rad].

    Returns
    -------
    int
        0 = ok, 1 = non-finite or runaway state.
    """
    Z = int(P[P_Z])
    rb, ri, ro, cr = P[P_RB], P[P_RI], P[P_RO], P[P_CR]
    ktot, mi, mo = P[P_KTOT], P[P_MI], P[P_MO]
    fr, grav, kh, ch = P[P_FR], P[P_G], P[P_KH], P[P_CH]
    dfac, v0min, rm = P[P_DFAC], P[P_V0MIN], P[P_RM]
    c1, s1, ftf, slip = P[P_C1], P[P_S1], P[P_FTF], P[P_SLIP]
    bci, bco, k3tot = P[P_BI], P[P_BO], ktot ** (1.0 / 3.0)
    dkind = int(D[D_KIND])
    dhalf, ddepth, dang, reffi, reffo, coslim = (D[D_HALF], D[D_DEPTH], D[D_ANGLE],
                                                 D[D_REFFI], D[D_REFFO], D[D_COSLIM])
    for k in range(n_steps):
        wi = omega[k]
        wc = wi * ftf * (1.0 - slip)
        xi, yi, vxi, vyi, thi = S[S_XI], S[S_YI], S[S_VXI], S[S_VYI], S[S_THI]
        xo, yo, vxo, vyo = S[S_XO], S[S_YO], S[S_VXO], S[S_VYO]
        thc, phib = S[S_THC], S[S_XC]
        fxi = 0.0
        fyi = -fr - mi * grav
        fxo = -kh * xo - ch * vxo
        fyo = -kh * yo - ch * vyo - mo * grav
        udx = 0.0
        udy = 0.0
        if dkind == 1:
            udx, udy = math.cos(dang), math.sin(dang)
        elif dkind == 2:
            udx, udy = math.cos(dang + thi), math.sin(dang + thi)
        elif dkind == 3:
            udx, udy = math.cos(dang + phib), math.sin(dang + phib)
        cj, sj = math.cos(thc), math.sin(thc)
        rx = xi - xo
        ry = yi - yo
        rvx = vxi - vxo
        rvy = vyi - vyo
        fmax = 0.0
        for j in range(Z):
            depth = 0.0
            if dkind != 0:
                # the ball's load from the undamaged approach of the series pair, Q^(1/3)
                q3 = k3tot * math.sqrt(max(rx * cj + ry * sj - cr, 0.0))
                if dkind == 1 and cj * udx + sj * udy > coslim:
                    depth = contact_drop(_arc(cj, sj, udx, udy, ro), dhalf, ddepth, reffo,
                                         bco * q3)
                elif dkind == 2 and cj * udx + sj * udy > coslim:
                    depth = contact_drop(_arc(cj, sj, udx, udy, ri), dhalf, ddepth, reffi,
                                         bci * q3)
                elif dkind == 3 and j == 0:
                    if cj * udx + sj * udy > coslim:
                        depth = contact_drop(_arc(cj, sj, udx, udy, rb), dhalf, ddepth, reffo,
                                             bco * q3)
                    elif -(cj * udx + sj * udy) > coslim:
                        depth = contact_drop(_arc(-cj, -sj, udx, udy, rb), dhalf, ddepth, reffi,
                                             bci * q3)
            d = rx * cj + ry * sj - cr - depth
            if d > 0.0:
                ddot = rvx * cj + rvy * sj
                if V0[j] == 0.0:
                    V0[j] = max(abs(ddot), v0min)
                f = hertz_damped_force(d, ddot, ktot, V0[j], dfac)
                fxi -= f * cj
                fyi -= f * sj
                fxo += f * cj
                fyo += f * sj
                if f > fmax:
                    fmax = f
            else:
                V0[j] = 0.0
            cj, sj = cj * c1 - sj * s1, sj * c1 + cj * s1
        vxi, vyi, vxo, vyo = step_rings(S, acc, k, dt, mi, mo, fxi, fyi, fxo, fyo,
                                        xi, yi, thi, wi, vxi, vyi, xo, yo, vxo, vyo)
        S[S_THC] = thc + dt * wc
        S[S_WC] = wc
        S[S_XC] = phib - dt * wc * rm / rb
        if (g0 + k) % rec_every == 0:
            r = (g0 + k) // rec_every - rec_base
            rec_wc[r] = wc
            rec_fmax[r] = fmax
            rec_xi[r, 0] = S[S_XI]
            rec_xi[r, 1] = S[S_YI]
            chk = S[S_XI] + S[S_YI] + S[S_XO] + S[S_YO]
            if not math.isfinite(chk) or abs(S[S_XI]) + abs(S[S_YI]) > 1e-3:
                return 1
    return 0
