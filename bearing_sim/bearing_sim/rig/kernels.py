"""Compiled inner loops (numba) of the rig's signal chain.

Each kernel does, per sample, the arithmetic of the stage it serves (the physics and the
formulas are in the stage's module: :mod:`.gearbox`, :mod:`.housing`, :mod:`.sensors`):

- :func:`sincos`: sine and cosine by a Cody-Waite reduction to [-pi/4, pi/4] and the
  fdlibm minimax polynomials, branch-free, so a loop of it compiles to SIMD code (within
  1 ulp of the C library for ``|x| < 1.6e6`` rad; about 5x faster than a loop of
  ``math.sin``/``math.cos`` on a 2 GHz EPYC);
- :func:`drivetrain_lines`: the shaft harmonics and gear meshes of a block, each line's
  phase taken relative to the block's first angle (so the reduction works on small angles
  however long the run, and the absolute phase is one C-library call per line and block);
- :func:`shaft_angles`: the shaft angle and speed ratio of a block, once for every path;
- :func:`housing_input`: those lines plus the bearing's acceleration and the structural noise;
- :func:`order_lines`: a structural path's own shaft-order lines (the same phasors, each line
  with its own speed exponent), added to a block of :func:`housing_input`;
- :func:`housing_modes`: the transmissibility ``x - sum_i p_i H_i(x)`` of the housing modes,
  each a cascade of second-order sections in direct form II transposed, the operations of
  ``scipy.signal.sosfilt`` in its order (bit-identical);
- :func:`accelerometer`: projection on the measuring axes, sensor filter (sections as
  above), gain, noise and clipping, into a (channel, sample) buffer.

No fast-math: the reduction needs its operations in the written order, and the results do
not depend on whether the CPU has fused multiply-add.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ['sincos', 'drivetrain_lines', 'shaft_angles', 'housing_input', 'order_lines',
           'housing_modes', 'accelerometer']

# pi/2 in three parts of 33 significant bits each (fdlibm's pio2_1, pio2_2, pio2_3): q * part
# is exact for |q| < 2^20, so the reduction is exact to ~1e-37 rad for |x| < 1.6e6 rad.
_PIO2_1 = 1.57079632673412561417e+00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_TWO_OVER_PI = 6.36619772367581382433e-01
# fdlibm __kernel_sin / __kernel_cos on [-pi/4, pi/4] (errors below 2^-58).
_S1, _S2, _S3 = (-1.66666666666666324348e-01, 8.33333333332248946124e-03,
                 -1.98412698298579493134e-04)
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = (-2.75573143513906633035e-07, 2.08757232129817482790e-09,
                 -1.13596475577881948265e-11)


@njit(cache=True, inline='always', error_model='numpy')
def sincos(x):
    """``(sin x, cos x)`` for ``|x| < 1.6e6`` rad, within 1 ulp of the C library.

    Parameters
    ----------
    x : float
        Angle [rad].

    Returns
    -------
    (float, float)
        Sine and cosine of ``x``.
    """
    q = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - q * _PIO2_1) - q * _PIO2_2) - q * _PIO2_3
    z = r * r
    s = r + z * r * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz)
             + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6))))))
    m = q - 4.0 * math.floor(0.25 * q)          # quadrant 0..3
    odd = (m == 1.0) | (m == 3.0)
    sq = c if odd else s
    cq = s if odd else c
    return (-sq if m >= 2.0 else sq), (-cq if (m == 1.0) | (m == 2.0) else cq)


@njit(cache=True, nogil=True, error_model='numpy')
def drivetrain_lines(theta0, phi, scale, orders, coef, mesh_shafts, mesh_dirs, mesh_modulation,
                     axial_share, out):
    """Shaft harmonics and gear meshes of one block (:func:`.gearbox.drivetrain_vibration`).

    Parameters
    ----------
    theta0 : float
        Intermediate shaft angle the block's phases are taken from [rad].
    phi : (n,) ndarray
        Shaft angle at each sample minus ``theta0`` [rad].
    scale : (n,) ndarray
        Inertial scaling ``(w / w_ref)**2`` at each sample.
    orders : (n_s + n_m,) ndarray
        Speed of each shaft, then of each of the ``n_m`` meshes, as a multiple of the monitored
        shaft's.
    coef : (n_s + n_m, n_h) complex ndarray
        ``c_h`` of each line (amplitude [m/s^2] and phase), harmonic ``h = 1..n_h`` in column
        ``h - 1`` (zeros beyond a line's number of harmonics).
    mesh_shafts : (n_m, 2) int ndarray
        The two shafts (indices into the first ``n_s`` lines) that modulate each mesh.
    mesh_dirs : (n_m, 3) ndarray
        Direction cosines of each mesh's force.
    mesh_modulation : float
        Depth of the modulation of each mesh by each of its shafts.
    axial_share : float
        Share of the rotating shaft excitation's y component seen axially.
    out : (n, 3) ndarray
        Written: acceleration [m/s^2] along x, y, z.
    """
    zr, zi = _phasors(theta0, phi, orders)
    rr, ri, g = _line_sums(zr, zi, coef, mesh_shafts.shape[0])
    for i in range(phi.size):
        out[i, 0], out[i, 1], out[i, 2] = _lines(i, zr, rr, ri, g, scale[i], mesh_shafts,
                                                 mesh_dirs, mesh_modulation, axial_share)


@njit(cache=True, nogil=True, error_model='numpy')
def shaft_angles(dt, speed, reference_speed):
    """The shaft angle of each sample of a block after its start and the speed over the
    reference speed, which :func:`housing_input` and :func:`order_lines` take.

    Parameters
    ----------
    dt : float
        Sample interval [s].
    speed : (n,) ndarray
        Intermediate shaft speed at each sample [rad/s].
    reference_speed : float
        Speed at which the line amplitudes and the noise rms hold [rad/s].

    Returns
    -------
    phi : (n,) ndarray
        ``dt * (speed[0] + ... + speed[i])`` [rad].
    q : (n,) ndarray
        ``speed / reference_speed`` [-].
    """
    return _angles(dt, speed, reference_speed)


@njit(cache=True, nogil=True, error_model='numpy')
def housing_input(theta0, phi, q, bearing, noise, orders, coef, mesh_shafts, mesh_dirs,
                  mesh_modulation, axial_share, out):
    """Acceleration at the housing mounting of one block: drivetrain lines + bearing + noise.

    Parameters
    ----------
    theta0 : float
        Intermediate shaft angle at the last sample of the previous block [rad].
    phi, q : (n,) ndarray
        The block's shaft angles after ``theta0`` [rad] and speeds over the reference speed
        [-] (:func:`shaft_angles`); the line amplitudes and the noise rms hold at the
        reference speed.
    bearing : (n, 2) ndarray
        Outer-ring acceleration x, y [m/s^2].
    noise : (n, 3) ndarray
        Structural noise at the reference speed [m/s^2] (scaled by ``(w / w_ref)**2``);
        ``(0, 0)`` for none.
    orders, coef, mesh_shafts, mesh_dirs, mesh_modulation, axial_share
        As :func:`drivetrain_lines`.
    out : (n, 3) ndarray
        Written [m/s^2].

    Returns
    -------
    float
        Shaft angle at the block's last sample [rad].
    """
    n = phi.size
    scale = q * q
    zr, zi = _phasors(theta0, phi, orders)
    rr, ri, g = _line_sums(zr, zi, coef, mesh_shafts.shape[0])
    noisy = noise.shape[0] > 0
    for i in range(n):
        x, y, z = _lines(i, zr, rr, ri, g, scale[i], mesh_shafts, mesh_dirs, mesh_modulation,
                         axial_share)
        x += bearing[i, 0]
        y += bearing[i, 1]
        if noisy:
            x += noise[i, 0] * scale[i]
            y += noise[i, 1] * scale[i]
            z += noise[i, 2] * scale[i]
        out[i, 0] = x
        out[i, 1] = y
        out[i, 2] = z
    return theta0 + phi[n - 1] if n else theta0


@njit(cache=True, nogil=True, error_model='numpy')
def order_lines(theta0, phi, q, orders, coef, exponents, axial_share, out):
    """Add a path's shaft-order lines to one block of :func:`housing_input` (in place).

    Line ``k`` is the rotating excitation ``x + i y = c_k exp(i orders[k] theta)`` scaled by
    ``(w / w_ref)**exponents[k]``, its axial share ``axial_share y``, like the shaft lines of
    :func:`drivetrain_lines`; the angle is the one :func:`housing_input` takes (the same
    ``phi``, so the lines stay locked to the drivetrain's). The speed scaling is computed once
    for each run of lines with the same exponent (a rig file's harmonics share one).

    Parameters
    ----------
    theta0, phi, q
        As :func:`housing_input` [rad, rad, -].
    orders : (n_o,) ndarray
        Each line's frequency as a multiple of the monitored shaft speed.
    coef : (n_o,) complex ndarray
        Peak amplitude [m/s^2] and phase of each line at the reference speed.
    exponents : (n_o,) ndarray
        Speed exponent of each line's amplitude.
    axial_share : float
        Share of the y component seen axially.
    out : (n, 3) ndarray
        Added to [m/s^2].
    """
    n = phi.size
    zr, zi = _phasors(theta0, phi, orders)
    sc = np.empty(n)
    for k in range(orders.size):
        cr, ci, e = coef[k].real, coef[k].imag, exponents[k]
        if k == 0 or e != exponents[k - 1]:
            for i in range(n):
                sc[i] = q[i] ** e
        for i in range(n):
            x = (cr * zr[k, i] - ci * zi[k, i]) * sc[i]
            y = (cr * zi[k, i] + ci * zr[k, i]) * sc[i]
            out[i, 0] += x
            out[i, 1] += y
            out[i, 2] += axial_share * y


@njit(cache=True, inline='always', error_model='numpy')
def _angles(dt, speed, reference_speed):
    """Shaft angle of each sample after the block's start, ``dt * (speed[0] + ... + speed[i])``
    [rad], and the speed over the reference speed [-]."""
    n = speed.size
    phi = np.empty(n)
    q = np.empty(n)
    acc = 0.0
    for i in range(n):
        acc += speed[i]
        phi[i] = dt * acc
        q[i] = speed[i] / reference_speed
    return phi, q


@njit(cache=True, inline='always', error_model='numpy')
def _phasors(theta0, phi, orders):
    """``exp(i orders[k] (theta0 + phi))`` of every line k and sample, as (real, imaginary)
    arrays."""
    n = phi.size
    zr = np.empty((orders.size, n))
    zi = np.empty((orders.size, n))
    for k in range(orders.size):
        o = orders[k]
        ar, ai = math.cos(o * theta0), math.sin(o * theta0)
        for i in range(n):
            s, c = sincos(o * phi[i])
            zr[k, i] = ar * c - ai * s
            zi[k, i] = ar * s + ai * c
    return zr, zi


@njit(cache=True, inline='always', error_model='numpy')
def _line_sums(zr, zi, coef, n_mesh):
    """Each line's ``sum_h c_h z^h`` by Horner's rule, sample loops innermost (SIMD): the shafts'
    sum (real, imaginary: the rotating x + i y excitation) and each of the last ``n_mesh`` lines'
    (the meshes') real part (n_mesh, n)."""
    n_lines, n_h = coef.shape
    n = zr.shape[1]
    rr = np.zeros(n)
    ri = np.zeros(n)
    g = np.empty((n_mesh, n))
    hr = np.empty(n)
    hi = np.empty(n)
    for k in range(n_lines):
        hr[:] = 0.0
        hi[:] = 0.0
        for j in range(n_h - 1, -1, -1):
            cr, ci = coef[k, j].real, coef[k, j].imag
            for i in range(n):
                a = hr[i] + cr
                b = hi[i] + ci
                hr[i] = a * zr[k, i] - b * zi[k, i]
                hi[i] = a * zi[k, i] + b * zr[k, i]
        if k < n_lines - n_mesh:
            for i in range(n):
                rr[i] += hr[i]
                ri[i] += hi[i]
        else:
            g[k - n_lines + n_mesh] = hr
    return rr, ri, g


@njit(cache=True, inline='always', error_model='numpy')
def _lines(i, zr, rr, ri, g, sc, mesh_shafts, mesh_dirs, mesh_modulation, axial_share):
    """x, y, z of the drivetrain lines at sample ``i`` (scaling ``sc``)."""
    x = rr[i] * sc
    y = ri[i] * sc
    z = axial_share * y
    for m in range(mesh_shafts.shape[0]):
        am = 1.0 + mesh_modulation * (zr[mesh_shafts[m, 0], i] + zr[mesh_shafts[m, 1], i])
        gm = g[m, i] * (am * sc)
        x += gm * mesh_dirs[m, 0]
        y += gm * mesh_dirs[m, 1]
        z += gm * mesh_dirs[m, 2]
    return x, y, z


@njit(cache=True, inline='always', error_model='numpy')
def _sections(sos, zi, x):
    """One sample ``x`` through the cascade ``sos`` with state ``zi`` (n_sections, 2), updated."""
    for s in range(sos.shape[0]):
        y = sos[s, 0] * x + zi[s, 0]
        zi[s, 0] = sos[s, 1] * x - sos[s, 4] * y + zi[s, 1]
        zi[s, 1] = sos[s, 2] * x - sos[s, 5] * y
        x = y
    return x


@njit(cache=True, nogil=True, error_model='numpy')
def housing_modes(x, sos, zi, participation, out):
    """Housing transmissibility: ``out = x - sum_m p_m H_m(x)``, modes in order.

    Parameters
    ----------
    x : (n, n_dirs) ndarray
        Base acceleration [m/s^2].
    sos : (n_modes, n_sections, 6) ndarray
        Each mode's high-pass ``s^2 / (s^2 + 2 zeta w s + w^2)`` as sections.
    zi : (n_modes, n_dirs, n_sections, 2) ndarray
        Filter states, carried (updated in place).
    participation : (n_modes,) ndarray
        Effective-mass share of each mode; a mode with 0 is skipped.
    out : (n, n_dirs) ndarray
        Written.
    """
    n, n_dirs = x.shape
    for i in range(n):
        for c in range(n_dirs):
            v = x[i, c]
            y = v
            for m in range(sos.shape[0]):
                p = participation[m]
                if p != 0.0:
                    y -= p * _sections(sos[m], zi[m, c], v)
            out[i, c] = y


@njit(cache=True, nogil=True, error_model='numpy')
def accelerometer(x, projection, sos, zi, gain, noise, range_m_s2, out, offset):
    """One accelerometer on one block (:class:`.sensors.Accelerometer`).

    Parameters
    ----------
    x : (n, 3) ndarray
        Housing acceleration [m/s^2].
    projection : (n_ch, 3) ndarray
        Each channel's axis plus its cross-axis share.
    sos : (n_sections, 6) ndarray
        Resonance and ICP high-pass.
    zi : (n_ch, n_sections, 2) ndarray
        Filter states, carried (updated in place).
    gain : float
        Real / nominal sensitivity.
    noise : (n, n_ch) ndarray
        Electrical noise to add [m/s^2] (``(0, 0)`` for none).
    range_m_s2 : float
        Clipping level [m/s^2].
    out : (n_ch, >= offset + n) ndarray
        Written from column ``offset`` on [m/s^2].
    offset : int
    """
    n = x.shape[0]
    n_ch = projection.shape[0]
    noisy = noise.shape[0] > 0
    for i in range(n):
        x0, x1, x2 = x[i, 0], x[i, 1], x[i, 2]
        for c in range(n_ch):
            a = x0 * projection[c, 0] + x1 * projection[c, 1] + x2 * projection[c, 2]
            y = _sections(sos, zi[c], a) * gain
            if noisy:
                y += noise[i, c]
            out[c, offset + i] = min(max(y, -range_m_s2), range_m_s2)
