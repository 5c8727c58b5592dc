"""Configuration of the bearing model: :class:`ModelConfig`, :class:`Defect`, errors.

Everything is validated on construction; a bad value raises ``ValueError`` whose
message names the parameter and says what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Optional, Tuple, Union

from bearing_common.catalog import Bearing, CatalogError, bearing_names, load_bearing

DEFECT_KINDS = ('outer_race', 'inner_race', 'ball')
MODES = ('multibody', 'reduced')
INTEGRATORS = ('fast', 'reference')
#: Deepest operating preload the model accepts, as a fraction of the ball diameter (20 um for
#: a 6205): a deep-groove bearing's fits and temperatures take its clearance a few micrometres
#: below zero at most; a larger negative value is a typing error (mm for m, diametral for radial).
OPERATING_PRELOAD_LIMIT = 0.0025


def operating_clearance_range_m(element_diameter_m: float) -> Tuple[float, float]:
    """The operating clearances the model takes [m], both ends included: from a preload of
    :data:`OPERATING_PRELOAD_LIMIT` x the ball diameter (negative) to a clearance of 1 % of it."""
    return -OPERATING_PRELOAD_LIMIT * element_diameter_m, 0.01 * element_diameter_m


class ModelDivergedError(RuntimeError):
    """The integration produced a non-finite or runaway state (nothing is published)."""


def _finite(name: str, v, lo=None, hi=None, lo_open=False) -> float:
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number, got {v!r}') from None
    if not math.isfinite(v):
        raise ValueError(f'{name} must be finite, got {v!r}')
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise ValueError(f'{name} must be {">" if lo_open else ">="} {lo}, got {v!r}')
    if hi is not None and v > hi:
        raise ValueError(f'{name} must be <= {hi}, got {v!r}')
    return v


def max_track_offset_m(bearing: Bearing) -> float:
    """Farthest a spall on one of ``bearing``'s balls lies from the ball's rolling track [m]:
    a quarter of the ball's circumference (the track's pole)."""
    return 0.25 * math.pi * bearing.element_diameter_m


@dataclass(frozen=True)
class Defect:
    """A localized spall, described as raceway or ball geometry.

    Parameters
    ----------
    kind : {'outer_race', 'inner_race', 'ball'}
        Where the spall is. Inner-race spalls turn with the inner ring; a ball spall sits
        on ball 0 and orbits and spins with it.
    diameter_m : float
        Length of the spall in the rolling direction [m] (seed: 2 mm).
    depth_m : float
        Depth of the pit [m]. The ball centre drops by at most
        ``R_eff - sqrt(R_eff^2 - (L/2)^2)``, so a deep pit is limited by its length.
    width_m : float, optional
        Extent across the raceway [m]; default = ``diameter_m`` (round spall). Only checked
        against the raceway (the planar model has no axial extent).
    angle_rad : float, optional
        Angular position [rad], counter-clockwise from +x (horizontal): the outer-race
        spall's fixed position (default -pi/2, the centre of the load zone, load in -y);
        the inner-race spall's position at t = 0 (default -pi/2); the ball spall's
        direction on ball 0 at t = 0 (default 0).
    track_offset_m : float, optional
        Ball spall only: distance [m] on the ball's surface from the spall's centre to the
        ball's rolling track, the great circle that meets the races (default 0: on it). A
        ball's rolling axis is not fixed to the ball, so an EDM pit need not lie on its track.
        A pit whose edge stays clear of the contact ellipses (offset >= semi-major axis +
        half the width, :func:`~bearing_sim.model.defect_geometry.ball_spall_meets_races`)
        never meets a race: the ball rolls past it without impacts, and the damaged bearing
        shows only its broadband defect noise (``ModelConfig.defect_noise_force_n``). At
        most a quarter of the ball's circumference (the pole of the track).
    """

    kind: str = 'outer_race'
    diameter_m: float = 2.0e-3
    depth_m: float = 0.2e-3
    width_m: Optional[float] = None
    angle_rad: Optional[float] = None
    track_offset_m: float = 0.0

    def __post_init__(self):
        if self.kind not in DEFECT_KINDS:
            raise ValueError(f'defect.kind must be one of {", ".join(DEFECT_KINDS)}, '
                             f'got {self.kind!r}')
        _finite('defect.diameter_m', self.diameter_m, 0.0, lo_open=True)
        _finite('defect.depth_m', self.depth_m, 0.0, lo_open=True)
        if self.width_m is not None:
            _finite('defect.width_m', self.width_m, 0.0, lo_open=True)
        if self.angle_rad is not None:
            _finite('defect.angle_rad', self.angle_rad)
        _finite('defect.track_offset_m', self.track_offset_m, 0.0)
        if self.track_offset_m and self.kind != 'ball':
            raise ValueError(f'defect.track_offset_m is for a ball spall only (a {self.kind} '
                             f'spall lies on its raceway); give 0 or condition ball')

    @property
    def width(self) -> float:
        return self.diameter_m if self.width_m is None else float(self.width_m)

    @property
    def angle(self) -> float:
        if self.angle_rad is not None:
            return float(self.angle_rad)
        return 0.0 if self.kind == 'ball' else -0.5 * math.pi

    def check_fits(self, b: Bearing) -> None:
        """Raise ``ValueError`` if the spall is larger than the surface it sits on."""
        if self.kind == 'outer_race':
            circ, thick = math.pi * b.outer_raceway_diameter_m, \
                0.5 * (b.outer_diameter_m - b.outer_raceway_diameter_m)
        elif self.kind == 'inner_race':
            circ, thick = math.pi * b.inner_raceway_diameter_m, \
                0.5 * (b.inner_raceway_diameter_m - b.bore_m)
        else:
            circ, thick = 0.5 * math.pi * b.element_diameter_m, 0.5 * b.element_diameter_m
        limit = circ / b.num_elements if self.kind != 'ball' else circ
        if self.diameter_m >= limit:
            raise ValueError(
                f'defect.diameter_m = {self.diameter_m} m is larger than the {self.kind} of '
                f'{b.name} allows for a localized spall (< {limit:.4g} m: '
                f'{"one ball spacing" if self.kind != "ball" else "half the ball circumference"});'
                f' give a smaller diameter')
        if self.width >= min(b.width_m, b.element_diameter_m):
            raise ValueError(f'defect.width_m = {self.width} m is wider than the raceway of '
                             f'{b.name} (< {min(b.width_m, b.element_diameter_m):.4g} m)')
        if self.depth_m >= thick:
            raise ValueError(f'defect.depth_m = {self.depth_m} m goes through the {self.kind} '
                             f'of {b.name} (< {thick:.4g} m)')
        pole = max_track_offset_m(b)
        if self.track_offset_m > pole:
            raise ValueError(f'defect.track_offset_m = {self.track_offset_m} m is farther from '
                             f'the rolling track than a ball of {b.name} reaches (<= {pole:.4g} '
                             f'm, a quarter of its circumference)')


@dataclass(frozen=True)
class ModelConfig:
    """Parameters of :class:`~bearing_sim.model.BearingModel` (SI units).

    Parameters
    ----------
    bearing : str or Bearing
        Catalog name (``bearing_common/bearings.yaml`` and ``$BEARING_CATALOG``): ER16K,
        SKF_6205_2RS, MFPT_NICE; or a :class:`~bearing_common.catalog.Bearing` the caller
        already loaded (the simulation node resolves its ``bearing`` / ``catalog_file`` once).
    radial_load_n : float
        Radial load on the shaft [N], acting in -y (vertical, down), >= 0.
    defect : Defect or None
        None = healthy.
    mode : {'multibody', 'reduced'}
        'multibody': rings, Z balls and cage as rigid bodies (planar Newton-Euler, Hertz,
        EHL traction). 'reduced': massless quasi-static balls, kinematic cage with slip
        (Sawalhi & Randall 2008), ~50x faster.
    output_rate_hz : float
        Output sample rate [Hz] (1 kHz .. 400 kHz).
    seed : int
        Seed of the random initial ball spacing within the pocket clearance and of the
        ball diameters.
    shaft_mass_kg, housing_mass_kg : float
        Mass of the shaft carried by the inner ring / of the housing moving with the outer
        ring [kg] (estimates for the SpectraQuest intermediate shaft and bearing block).
    housing_stiffness_n_m, housing_damping_ratio : float
        Restraint of the outer ring by the housing [N/m], [-] (x and y alike).
    restitution : float
        Coefficient of restitution c_e of the ball-race contacts (seed Eq. 1), 0 < c_e <= 1.
    cage_pocket_clearance_m, cage_guide_clearance_m : float
        Ball-pocket clearance per side and cage-ring radial guidance clearance [m].
    cage_slip : float
        Reduced mode only: cage speed = (1 - cage_slip) x kinematic FTF speed.
    ball_diameter_variation_m : float
        Multibody only: spread of the ball diameters of one bearing [m]; each ball's diameter
        is drawn (``seed``) uniformly within +-half of it. Default 0.5 um: the lot diameter
        variation V_DwL of ball grade G10 (ISO 3290-1:2014, Table 1).
    max_step_s : float or None
        Largest integration step [s]; None = 6.6e-6 s (multibody, fast integrator),
        2.5e-6 s (multibody, reference integrator), 1e-5 s (reduced). The step is
        1/(output_rate_hz * R) with the smallest integer R that satisfies it.
    defect_noise_force_n : float
        Random force between the rings while the bearing has a defect [N rms], white up to
        the output Nyquist frequency and independent in x and y (debris from the spall and
        the roughened surface around it: the broadband, non-periodic part of a damaged
        bearing's vibration, Randall & Antoni 2011, section 2.2). Its housing acceleration
        is the bearing block's linear response (:func:`~bearing_sim.model.defect_noise.
        block_accelerance`), added to the output; drawn from its own stream of ``seed``.
        0 (default) = none: a model without it is unchanged.
    operating_clearance_m : float or None
        Radial clearance of the mounted, running bearing [m] in place of the catalog's
        (unmounted, >= 0) ``radial_clearance_m``: interference fits and a warmer inner ring
        reduce it (SKF: reduction = effective interference x reduction factor per ring),
        and below zero the bearing is preloaded, every ball in contact at no load.
        None (default) = the catalog's. Within -0.0025 and +0.01 ball diameters.
    integrator : {'fast', 'reference'}
        Multibody time integration. 'fast' (default): the stiff part of the ball contact
        normal implicit and the traction film by the trapezoidal rule, ~6.5 us steps;
        'reference': the original semi-implicit Euler at ~2.44 us (2.67x more steps,
        bit-identical to before). Same physics; the fast one is within the accuracy goals
        on every damaged case and ``make validate`` passes with it (docs/model.md,
        Numerics, Fast integrator). Ignored in reduced mode.
    """

    bearing: Union[str, Bearing] = 'ER16K'
    radial_load_n: float = 500.0
    defect: Optional[Defect] = None
    mode: str = 'multibody'
    output_rate_hz: float = 51200.0
    seed: int = 0
    shaft_mass_kg: float = 0.5
    housing_mass_kg: float = 0.5
    housing_stiffness_n_m: float = 2.0e8
    housing_damping_ratio: float = 0.05
    restitution: float = 0.8
    cage_pocket_clearance_m: float = 0.05e-3
    cage_guide_clearance_m: float = 0.05e-3
    cage_slip: float = 0.01
    max_step_s: Optional[float] = None
    ball_diameter_variation_m: float = 0.5e-6
    integrator: str = 'fast'
    defect_noise_force_n: float = 0.0
    operating_clearance_m: Optional[float] = None
    bearing_data: Bearing = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        try:
            b = self.bearing if isinstance(self.bearing, Bearing) else load_bearing(self.bearing)
        except CatalogError as exc:
            raise ValueError(f'bearing: {exc}') from None
        except TypeError:
            raise ValueError(f'bearing must be a catalog name ({", ".join(bearing_names())}), '
                             f'got {self.bearing!r}') from None
        if b.element_type != 'ball':
            raise ValueError(f'bearing {b.name!r} has {b.element_type} elements; the model has '
                             'ball contacts only (Hertz n = 3/2): choose a ball bearing '
                             f'({", ".join(bearing_names())})')
        try:
            b.require_model_fields('the physics model')
        except CatalogError as exc:
            raise ValueError(f'bearing: {exc}') from None
        if self.operating_clearance_m is not None:
            _finite('operating_clearance_m', self.operating_clearance_m,
                    *operating_clearance_range_m(b.element_diameter_m))
            b = dataclasses.replace(b, radial_clearance_m=float(self.operating_clearance_m))
        object.__setattr__(self, 'bearing_data', b)
        _finite('radial_load_n', self.radial_load_n, 0.0, 1e6)
        if self.mode not in MODES:
            raise ValueError(f'mode must be one of {", ".join(MODES)}, got {self.mode!r}')
        _finite('output_rate_hz', self.output_rate_hz, 1000.0, 400000.0)
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ValueError(f'seed must be an integer >= 0, got {self.seed!r}')
        _finite('shaft_mass_kg', self.shaft_mass_kg, 0.0, 1e3)
        _finite('housing_mass_kg', self.housing_mass_kg, 0.0, 1e3)
        _finite('housing_stiffness_n_m', self.housing_stiffness_n_m, 1e5, 1e12)
        _finite('housing_damping_ratio', self.housing_damping_ratio, 0.0, 1.0)
        _finite('restitution', self.restitution, 0.0, 1.0, lo_open=True)
        _finite('cage_pocket_clearance_m', self.cage_pocket_clearance_m, 0.0,
                0.2 * b.element_diameter_m)
        _finite('cage_guide_clearance_m', self.cage_guide_clearance_m, 0.0,
                0.2 * b.element_diameter_m)
        _finite('cage_slip', self.cage_slip, 0.0, 0.5)
        _finite('ball_diameter_variation_m', self.ball_diameter_variation_m, 0.0,
                0.01 * b.element_diameter_m)
        _finite('defect_noise_force_n', self.defect_noise_force_n, 0.0, 1e5)
        if self.integrator not in INTEGRATORS:
            raise ValueError(f'integrator must be one of {", ".join(INTEGRATORS)} (multibody time '
                             f'integration; see docs/model.md), got {self.integrator!r}')
        if self.max_step_s is not None:
            _finite('max_step_s', self.max_step_s, 1e-8, 1e-4)
        if self.defect is not None:
            if not isinstance(self.defect, Defect):
                raise ValueError(f'defect must be a Defect or None, got {self.defect!r}')
            self.defect.check_fits(b)

    @property
    def step_limit_s(self) -> float:
        if self.max_step_s is not None:
            return float(self.max_step_s)
        if self.mode != 'multibody':
            return 1.0e-5
        return 6.6e-6 if self.integrator == 'fast' else 2.5e-6
