"""The bearing model: carried state, block-wise advance, anti-aliased output.

See ``docs/model.md`` for the physics and ``docs/architecture.md`` (Model API) for the
contract with the simulation node.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, Optional

import numpy as np

from bearing_common.units import STANDARD_GRAVITY_M_S2 as GRAVITY_M_S2

from . import kernels as kn
from .antialias import StreamingDecimator
from .cage import bearing_cage_pocket_stiffness
from .config import Defect, ModelConfig, ModelDivergedError
from .defect_geometry import ball_spall_meets_races, effective_radius, spall_drop
from .defect_noise import DefectNoise, block_accelerance, radial_stiffness
from .ehl import film_coefficients
from .hertz import (
    ball_flat_stiffness,
    ball_race_half_width_coefficients,
    ball_race_semi_major_coefficients,
    ball_race_stiffness,
    series_stiffness,
)
from .load_sharing import ball_loads

V0_MIN_M_S = 0.5          # floor of the impact velocity in seed Eq. 1 (persistent contacts)
U_MIN_M_S = 1e-3          # floor of the rolling speed in the slide-to-roll ratio
CAGE_ANGLE0_RAD = -0.5 * math.pi   # ball 0 starts at the bottom (load-zone centre)
FILM_MIN_M = 0.5e-6       # squeeze-film gap floor (order of the EHL film thickness)
FILM_RANGE_M = 100e-6     # squeeze film acts within this gap (h/R <= 0.025)
KNEE_INTERVAL_S = 19.5e-6  # fast integrator: light-load traction scale refresh interval
DEFECT_STEP_S = 6.6e-6    # fast integrator: longest (sub)step while a ball is over the defect ...
DEFECT_SUBSTEPS_ABOVE_S = 10e-6   # ... for steps longer than this (docs/model.md, Fast integrator)
MAX_PIECE_S = 1.0         # longer advance() calls are integrated in 1 s pieces (~32 B per step)


@dataclass
class BearingBlock:
    """One block of model output (see the Model API in docs/architecture.md)."""

    t0_s: float
    first_sample_index: int
    sample_rate_hz: float
    accel_m_s2: np.ndarray
    states: Dict[str, np.ndarray] = field(default_factory=dict)


class BearingModel:
    """Planar multi-body (or reduced) model of a radially loaded rolling-element bearing.

    Parameters
    ----------
    config : ModelConfig
        Validated configuration.
    """

    def __init__(self, config: ModelConfig):
        if not isinstance(config, ModelConfig):
            raise ValueError(f'config must be a ModelConfig, got {type(config).__name__}')
        self.config = cfg = config
        self.bearing = b = cfg.bearing_data
        fs = cfg.output_rate_hz
        self.factor = max(1, int(math.ceil(1.0 / (fs * cfg.step_limit_s) - 1e-9)))
        self.dt_s = 1.0 / (self.factor * fs)
        # fast integrator: light-load traction scale refreshed every ~19.5 us, as the
        # reference does with KNEE_EVERY steps of 2.44 us
        self._knee_every = max(1, int(round(KNEE_INTERVAL_S / self.dt_s)))
        # fast integrator: at steps above DEFECT_SUBSTEPS_ABOVE_S a step with a ball over the
        # defect is split into substeps of <= DEFECT_STEP_S (the impact at the spall edges;
        # docs/model.md, Fast integrator: not needed up to 9.77 us, and they spoil the
        # low-frequency band of validate's Table 3)
        self._defect_substeps = (max(1, int(math.ceil(self.dt_s / DEFECT_STEP_S - 1e-9)))
                                 if self.dt_s > DEFECT_SUBSTEPS_ABOVE_S else 1)
        self._dec = StreamingDecimator(self.factor, fs)
        self.z = b.num_elements
        self.ball_radius_m = 0.5 * b.element_diameter_m
        self.inner_race_radius_m = 0.5 * b.inner_raceway_diameter_m
        self.outer_race_radius_m = 0.5 * b.outer_raceway_diameter_m
        self.pitch_radius_m = 0.5 * b.pitch_diameter_m
        self.k_inner, self.k_outer = ball_race_stiffness(b)
        self.k_total = series_stiffness(self.k_inner, self.k_outer)
        self.ftf_order = b.fault_orders()['FTF']
        self._P = self._params()
        self._defect_noise = None
        if cfg.defect_noise_force_n > 0:
            kb = radial_stiffness(cfg.radial_load_n, self.k_total, self.z, b.radial_clearance_m)
            self._defect_noise = DefectNoise(
                cfg.defect_noise_force_n, fs,
                block_accelerance(self._P[kn.P_MI], self._P[kn.P_MO], kb, self._P[kn.P_KH],
                                  self._P[kn.P_CH]), cfg.seed)
        self._D = np.zeros(kn.D_LEN)
        self.defect: Optional[Defect] = None
        self.set_defect(cfg.defect)
        self._S = np.zeros(kn.S_LEN)
        self._B = np.zeros((self.z, kn.B_LEN))
        self._V0 = np.zeros((self.z, kn.C_LEN))
        self._started = False
        self._g_sim = 0
        self._k = 0
        self._pending = None

    # ------------------------------------------------------------------ public
    @property
    def sample_index(self) -> int:
        """Index of the next output sample."""
        return self._k

    @property
    def time_s(self) -> float:
        """Time of the next output sample [s]."""
        return self._k / self.config.output_rate_hz

    def samples_covered(self, speed_t_s) -> int:
        """The output sample index up to which knots ending at ``speed_t_s[-1]`` [s] suffice.

        :meth:`advance` integrates ``delay`` steps beyond its last output sample (the output
        anti-alias filter is centred), each at the speed at its midpoint. Up to the returned
        index (exclusive) every step's midpoint lies at or before the last knot, so advancing
        there now and on later with more knots gives the samples one call over all the knots
        gives, bit for bit (np.interp uses only the two knots around a time). Used to integrate
        a block as its shaft states arrive (:meth:`bearing_sim.emulator.RigEmulator.precompute`).

        Parameters
        ----------
        speed_t_s : array_like
            Knot times [s], as for :meth:`advance`.

        Returns
        -------
        int
            An absolute output sample index (may be <= :attr:`sample_index`: nothing yet).
        """
        t_last = float(np.asarray(speed_t_s, dtype=float)[-1])
        R, dt, delay = self.factor, self.dt_s, self._dec.delay
        steps = int(math.floor(t_last / dt + 0.5))      # steps g < steps have midpoints <= t_last
        while steps > 0 and (float(steps - 1) + 0.5) * dt > t_last:
            steps -= 1                                  # the exact float test advance makes
        return (steps - delay) // R

    def set_defect(self, defect: Optional[Defect]) -> None:
        """Switch the health state; effective from the next integrated step."""
        D = self._D
        D[:] = 0.0
        if defect is None:
            self.defect = None
            return
        if not isinstance(defect, Defect):
            raise ValueError(f'defect must be a Defect or None, got {defect!r}')
        defect.check_fits(self.bearing)
        self.defect = defect
        if not self.defect_meets_races:
            return              # a ball pit off the rolling track: defect noise, no impacts
        rb, ri, ro = self.ball_radius_m, self.inner_race_radius_m, self.outer_race_radius_m
        kind = {'outer_race': 1, 'inner_race': 2, 'ball': 3}[defect.kind]
        r_surface = {1: ro, 2: ri, 3: rb}[kind]
        half = 0.5 * defect.diameter_m
        D[kn.D_KIND] = kind
        D[kn.D_HALF] = half
        D[kn.D_DEPTH] = defect.depth_m
        D[kn.D_ANGLE] = defect.angle
        D[kn.D_REFFI] = effective_radius(rb, ri, outer=False)
        D[kn.D_REFFO] = effective_radius(rb, ro, outer=True)
        # window of the balls checked against the spall: its half length with a margin, and
        # at least the contact half-width a ball carrying the whole radial load would have
        # (a contact reaches a pit before its centre does: defect_geometry.contact_drop)
        c_b = max(ball_race_half_width_coefficients(self.bearing))
        b_guard = c_b * (self.config.radial_load_n + 10.0) ** (1.0 / 3.0)
        reach = max(1.5 * half, half + 1.5 * b_guard)
        D[kn.D_COSLIM] = math.cos(min(math.pi, reach / r_surface))

    @property
    def defect_meets_races(self) -> bool:
        """Whether the defect (if any) is ever under a ball-race contact: a race spall always,
        a ball spall while it reaches the contact band of its rolling track
        (:func:`~bearing_sim.model.defect_geometry.ball_spall_meets_races`; the widest contact
        is the heaviest-loaded ball's in static equilibrium under ``radial_load_n``)."""
        d = self.defect
        if d is None or d.kind != 'ball' or d.track_offset_m == 0.0:
            return d is not None
        q, _ = ball_loads(self.config.radial_load_n, self.k_total, self.z,
                          self.bearing.radial_clearance_m)
        a = max(ball_race_semi_major_coefficients(self.bearing)) * float(q.max()) ** (1 / 3)
        return ball_spall_meets_races(d.track_offset_m, d.width, a)

    def advance(self, n_samples: int, speed_t_s, speed_rad_s) -> BearingBlock:
        """Integrate and return the next ``n_samples`` output samples.

        Parameters
        ----------
        n_samples : int
            Number of output samples (>= 1).
        speed_t_s, speed_rad_s : array_like
            Shaft (inner ring) speed knots: absolute times [s] (strictly increasing) and
            speeds [rad/s] (>= 0), piecewise linear, covering
            ``[time_s, time_s + n_samples / output_rate_hz]``; one knot = constant speed.

        Returns
        -------
        BearingBlock

        Raises
        ------
        ValueError
            Bad arguments (the message names which).
        ModelDivergedError
            Non-finite or runaway state; nothing of the block is returned.
        """
        fs = self.config.output_rate_hz
        if isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) \
                or not 1 <= n_samples <= 1_000_000_000:
            raise ValueError(f'n_samples must be an integer in [1, 1e9], got {n_samples!r}')
        n = int(n_samples)
        kt = np.atleast_1d(np.asarray(speed_t_s, dtype=float))
        kw = np.atleast_1d(np.asarray(speed_rad_s, dtype=float))
        if kt.ndim != 1 or kt.shape != kw.shape or kt.size == 0:
            raise ValueError('speed_t_s and speed_rad_s must be 1-D arrays of the same length '
                             f'>= 1 (got shapes {kt.shape} and {kw.shape})')
        if not (np.all(np.isfinite(kt)) and np.all(np.isfinite(kw))):
            raise ValueError('speed_t_s / speed_rad_s contain NaN or inf; give finite knots')
        if np.any(kw < 0):
            raise ValueError(f'speed_rad_s must be >= 0 (shaft turning forward), got min '
                             f'{kw.min()!r} rad/s')
        if kt.size > 1:
            if np.any(np.diff(kt) <= 0):
                raise ValueError('speed_t_s must be strictly increasing')
            t_end = (self._k + n) / fs
            tol = 0.5 / fs
            if kt[0] > self.time_s + tol or kt[-1] < t_end - tol:
                raise ValueError(f'speed knots cover [{kt[0]:.6f}, {kt[-1]:.6f}] s but the block '
                                 f'needs [{self.time_s:.6f}, {t_end:.6f}] s; extend speed_t_s')
        if not self._started:
            self._start(float(np.interp(self.time_s, kt, kw)))
        # long calls are integrated in pieces of <= MAX_PIECE_S (bounded memory)
        piece = max(1, int(MAX_PIECE_S * fs))
        if n <= piece:
            return self._advance(n, kt, kw)
        t0, k0 = self.time_s, self._k
        parts = []
        while self._k < k0 + n:
            parts.append(self._advance(min(piece, k0 + n - self._k), kt, kw))
        states = {k: np.concatenate([b.states[k] for b in parts]) for k in parts[0].states}
        return BearingBlock(t0_s=t0, first_sample_index=k0, sample_rate_hz=fs,
                            accel_m_s2=np.concatenate([b.accel_m_s2 for b in parts]),
                            states=states)

    def _advance(self, n: int, kt: np.ndarray, kw: np.ndarray) -> BearingBlock:
        """Integrate ``n`` output samples (arguments already validated)."""
        fs = self.config.output_rate_hz
        R, dt = self.factor, self.dt_s
        target = (self._k + n) * R + self._dec.delay
        count = target - self._g_sim
        g0 = self._g_sim
        t_mid = (g0 + np.arange(count) + 0.5) * dt
        omega = np.interp(t_mid, kt, kw)
        acc = np.empty((count, 2))
        nrec = count // R
        rec_base = g0 // R
        rec_wc = np.empty(nrec)
        rec_fmax = np.empty(nrec)
        rec_xi = np.empty((nrec, 2))
        if self.config.mode == 'multibody':
            rec_spin = np.empty((nrec, self.z))
            if self.config.integrator == 'fast':
                status = kn.multibody_run_fast(count, dt, omega, g0, R, rec_base, self._S,
                                               self._B, self._V0, self._P, self._D, acc, rec_wc,
                                               rec_fmax, rec_spin, rec_xi, self._knee_every,
                                               self._defect_substeps)
            else:
                status = kn.multibody_run(count, dt, omega, g0, R, rec_base, self._S, self._B,
                                          self._V0, self._P, self._D, acc, rec_wc, rec_fmax,
                                          rec_spin, rec_xi)
        else:
            status = kn.reduced_run(count, dt, omega, g0, R, rec_base, self._S, self._V0[:, 0],
                                    self._P, self._D, acc, rec_wc, rec_fmax, rec_xi)
            spin = -rec_wc * self.pitch_radius_m / self.ball_radius_m
            rec_spin = np.repeat(spin[:, None], self.z, axis=1)
        if status != 0 or not np.all(np.isfinite(acc)):
            raise ModelDivergedError(
                'bearing model diverged (non-finite or runaway state) between '
                f't = {g0 * dt:.6f} s and {(g0 + count) * dt:.6f} s (mode {self.config.mode}, '
                f'integrator {self.config.integrator}, step {dt:.3g} s); reduce max_step_s or '
                'the load/speed')
        self._g_sim = target
        self._dec.push(acc)
        rec = {'cage_speed_rad_s': rec_wc, 'max_contact_force_n': rec_fmax,
               'ball_spin_rad_s': rec_spin, 'inner_ring_xy_m': rec_xi}
        if self._pending is None:
            self._pending = rec
        else:
            self._pending = {k: np.concatenate([self._pending[k], v]) for k, v in rec.items()}
        accel = self._dec.pull(self._k, n)
        if self._defect_noise is not None and self.defect is not None:
            accel = accel + self._defect_noise(n)
        states = {k: v[:n] for k, v in self._pending.items()}
        self._pending = {k: v[n:] for k, v in self._pending.items()}
        t_out = (self._k + np.arange(n)) / fs
        w_out = np.interp(t_out, kt, kw)
        states['shaft_speed_rad_s'] = w_out
        kin = self.ftf_order * w_out
        states['cage_slip'] = np.where(kin > 1e-9, 1.0 - states['cage_speed_rad_s'] /
                                       np.maximum(kin, 1e-9), 0.0)
        blk = BearingBlock(t0_s=self.time_s, first_sample_index=self._k, sample_rate_hz=fs,
                           accel_m_s2=accel, states=states)
        self._k += n
        return blk

    # ----------------------------------------------------------------- private
    def _params(self) -> np.ndarray:
        cfg, b = self.config, self.bearing
        P = np.zeros(kn.P_LEN)
        rb = self.ball_radius_m
        mb = b.element_mass_kg
        mo = b.outer_ring_mass_kg + cfg.housing_mass_kg
        eta = b.lubricant.dynamic_viscosity_pa_s
        kc = ball_flat_stiffness(b.element_diameter_m, b.material.youngs_modulus_pa,
                                 b.material.poisson_ratio)
        P[kn.P_Z] = self.z
        P[kn.P_RB] = rb
        P[kn.P_RI] = self.inner_race_radius_m
        P[kn.P_RO] = self.outer_race_radius_m
        P[kn.P_CR] = b.radial_clearance_m
        P[kn.P_KI] = self.k_inner
        P[kn.P_KO] = self.k_outer
        P[kn.P_KC] = kc
        P[kn.P_KG] = kc
        P[kn.P_MB] = mb
        P[kn.P_IB] = 0.4 * mb * rb ** 2
        P[kn.P_MI] = b.inner_ring_mass_kg + cfg.shaft_mass_kg
        P[kn.P_MO] = mo
        P[kn.P_MC] = b.cage_mass_kg
        P[kn.P_IC] = b.cage_mass_kg * self.pitch_radius_m ** 2
        P[kn.P_FR] = cfg.radial_load_n
        P[kn.P_G] = GRAVITY_M_S2
        P[kn.P_KH] = cfg.housing_stiffness_n_m
        P[kn.P_CH] = 2.0 * cfg.housing_damping_ratio * math.sqrt(cfg.housing_stiffness_n_m * mo)
        P[kn.P_DFAC] = 3.0 * (1.0 - cfg.restitution ** 2) / 4.0
        P[kn.P_V0MIN] = V0_MIN_M_S
        P[kn.P_MUMAX] = b.lubricant.traction_mu_max
        P[kn.P_KNEE] = b.lubricant.traction_sr_knee
        P[kn.P_UMIN] = U_MIN_M_S
        P[kn.P_CDRAG] = 3.0 * math.pi * eta * b.element_diameter_m          # Stokes drag
        P[kn.P_CSPIN] = math.pi * eta * b.element_diameter_m ** 3           # Stokes torque
        P[kn.P_RM] = self.pitch_radius_m
        P[kn.P_CP] = cfg.cage_pocket_clearance_m
        P[kn.P_CG] = cfg.cage_guide_clearance_m
        P[kn.P_CCAGE] = 0.0
        P[kn.P_C1] = math.cos(2 * math.pi / self.z)
        P[kn.P_S1] = math.sin(2 * math.pi / self.z)
        P[kn.P_KTOT] = self.k_total
        P[kn.P_FTF] = self.ftf_order
        P[kn.P_SLIP] = cfg.cage_slip if cfg.mode == 'reduced' else 0.0
        P[kn.P_SQ] = 6.0 * math.pi * eta * rb ** 2      # squeeze film F = 6 pi eta R^2 h_dot / h
        P[kn.P_HMIN] = FILM_MIN_M
        P[kn.P_HON] = FILM_RANGE_M
        P[kn.P_BI], P[kn.P_BO] = ball_race_half_width_coefficients(b)
        (P[kn.P_HCI], P[kn.P_PCI]), (P[kn.P_HCO], P[kn.P_PCO]) = film_coefficients(b)
        P[kn.P_ETA] = eta
        P[kn.P_ALPHA] = b.lubricant.pressure_viscosity_pa_inv
        P[kn.P_KBAR] = bearing_cage_pocket_stiffness(b)     # cage bars, in series with Hertz
        return P

    def _race_drops(self, psi: float):
        """(inner, outer) drop [m] of a ball at angle ``psi`` into a race spall at t = 0."""
        D = self._D
        if D[kn.D_KIND] not in (1, 2):
            return 0.0, 0.0
        outer = D[kn.D_KIND] == 1
        r_race = self.outer_race_radius_m if outer else self.inner_race_radius_m
        arc = r_race * math.remainder(psi - D[kn.D_ANGLE], 2 * math.pi)
        drop = spall_drop(arc, D[kn.D_HALF], D[kn.D_DEPTH],
                          D[kn.D_REFFO] if outer else D[kn.D_REFFI])
        return (0.0, drop) if outer else (drop, 0.0)

    def _start(self, omega0: float) -> None:
        """Static equilibrium under load and gravity, kinematic speeds at ``omega0``."""
        P, S, B = self._P, self._S, self._B
        g = GRAVITY_M_S2
        mi, mo, mb, mc = P[kn.P_MI], P[kn.P_MO], P[kn.P_MB], P[kn.P_MC]
        f_total = self.config.radial_load_n + mi * g
        rng = np.random.default_rng(self.config.seed)
        jitter = rng.uniform(-0.5, 0.5, self.z) * P[kn.P_CP] / self.pitch_radius_m
        # ball diameters of one lot: uniform within the lot diameter variation (ISO 3290-1)
        excess = rng.uniform(-0.5, 0.5, self.z) * self.config.ball_diameter_variation_m
        if self.config.mode == 'reduced':
            jitter[:] = 0.0
            excess[:] = 0.0
        B[:, kn.B_DR] = 0.5 * excess
        psi = CAGE_ANGLE0_RAD + 2 * math.pi * np.arange(self.z) / self.z + jitter
        drops = np.array([self._race_drops(p) for p in psi])      # (Z, 2): inner, outer
        _, e = ball_loads(f_total, self.k_total, self.z,
                          self.bearing.radial_clearance_m + drops.sum(axis=1) - excess,
                          CAGE_ANGLE0_RAD)
        carried = mo + (self.z * mb + mc if self.config.mode == 'multibody' else 0.0)
        yo = -(f_total + carried * g) / P[kn.P_KH]
        S[kn.S_YO] = yo
        S[kn.S_YI] = yo - e
        S[kn.S_THC] = CAGE_ANGLE0_RAD
        wc = self.ftf_order * omega0
        if self.config.mode == 'reduced':
            S[kn.S_WC] = wc * (1.0 - self.config.cage_slip)
            S[kn.S_XC] = 0.0
            self._started = True
            return
        S[kn.S_XC], S[kn.S_YC] = 0.0, yo - self.config.cage_guide_clearance_m  # on its land
        S[kn.S_WC] = wc
        split = self.k_outer ** (2 / 3) / (self.k_inner ** (2 / 3) + self.k_outer ** (2 / 3))
        rb, ri, rm = self.ball_radius_m, self.inner_race_radius_m, self.pitch_radius_m
        for j in range(self.z):
            drop_i, drop_o = drops[j]      # a ball that starts on a race spall sits in it
            psi = CAGE_ANGLE0_RAD + 2 * math.pi * j / self.z + jitter[j]
            d_tot = (e * (-math.sin(psi)) - self.bearing.radial_clearance_m - drop_i - drop_o
                     + excess[j])
            d_in = split * d_tot if d_tot > 0 else 0.0
            r = ri + rb + B[j, kn.B_DR] - drop_i - d_in
            B[j, kn.B_X] = r * math.cos(psi)
            B[j, kn.B_Y] = S[kn.S_YI] + r * math.sin(psi)
            B[j, kn.B_VX] = -wc * rm * math.sin(psi)
            B[j, kn.B_VY] = wc * rm * math.cos(psi)
            B[j, kn.B_W] = -wc * rm / rb
        self._started = True
