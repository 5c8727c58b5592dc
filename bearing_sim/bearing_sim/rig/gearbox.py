"""The rig's drivetrain (direct drive or spur stages) and the periodic vibration it puts on the
housing.

The seed (SpectraQuest Gearbox Prognostics Simulator, seed section 3): shafts ``input``
(driven by the motor) with pinion z1, ``intermediate`` (the monitored bearing's shaft) with
gear z2 and pinion z3, ``output`` with gear z4. Speed ratios::

    motor / intermediate = z2 / z1   (first stage, 5/2 in the seed)
    intermediate / output = z4 / z3  (second stage)

Gear-mesh frequencies: ``f_mesh1 = z1 f_input = z2 f_intermediate``,
``f_mesh2 = z3 f_intermediate = z4 f_output``. A direct drive (the CWRU stand) has one
shaft, the motor's, and no mesh.

What a housing accelerometer sees from the drivetrain (Randall, *Vibration-based
Condition Monitoring*, Wiley 2011, ch. 2): harmonics of each shaft's speed (residual
unbalance, misalignment, run-out) and harmonics of each gear-mesh frequency (transmission
error), amplitude-modulated by the speeds of the two shafts of the mesh (sidebands at
``k f_mesh +- f_shaft``). Both are inertial excitations: the acceleration they cause grows
with the square of the speed, so amplitudes are given at a reference speed and scaled by
``(w / w_ref)**2``. All phases come from the integrated shaft angle, so the components
follow any speed profile and stay continuous from block to block.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np

from .errors import RigConfigError
from .kernels import drivetrain_lines

#: Names of the shafts of a drivetrain of 0, 1 or 2 stages when the rig file names none.
DEFAULT_SHAFT_NAMES = {1: ('motor',), 2: ('input', 'output'),
                       3: ('input', 'intermediate', 'output')}
SHAFTS = DEFAULT_SHAFT_NAMES[3]

#: Direction cosines (x horizontal, y vertical, z axial) of the gear-mesh force of each
#: stage at the monitored housing: along the line of action of a 20 deg pressure-angle
#: spur mesh; spur gears put almost nothing axially (5 % from misalignment). Stage ``s``
#: takes entry ``s % 2`` (the meshes of consecutive stages sit on opposite sides of the shaft).
MESH_DIRECTIONS = (
    (math.cos(math.radians(20.0)), math.sin(math.radians(20.0)), 0.05),
    (math.cos(math.radians(160.0)), math.sin(math.radians(160.0)), 0.05),
)
#: Share of a shaft harmonic seen axially (misalignment couples radial run-out into z).
SHAFT_AXIAL_SHARE = 0.3


@dataclass(frozen=True)
class Gearbox:
    """The rig's drivetrain: the motor shaft, then one shaft more per spur stage.

    Shaft 0 is driven by the motor; stage ``s`` meshes the pinion ``stages[s][0]`` on shaft
    ``s`` with the gear ``stages[s][1]`` on shaft ``s + 1``. No stage is a direct drive
    (the motor shaft carries the bearings). The seed: two stages (32/80, 48/72), the
    monitored bearing on shaft 1 (intermediate).

    Parameters
    ----------
    stages : tuple of (int, int)
        Teeth (driver, driven) of each stage, from the motor on.
    monitored_shaft : int
        Index of the shaft of the monitored bearing (0 = motor shaft); ``shaft_state`` is
        its speed.
    shaft_names : tuple of str
        One name per shaft; empty = :data:`DEFAULT_SHAFT_NAMES` (or ``shaft_<i>``).
    """

    stages: Tuple[Tuple[int, int], ...] = ((32, 80), (48, 72))
    monitored_shaft: int = 1
    shaft_names: Tuple[str, ...] = ()

    def __post_init__(self):
        stages = tuple(tuple(st) for st in self.stages)
        for s, st in enumerate(stages):
            if len(st) != 2:
                raise RigConfigError('gearbox',
                                     f'stage {s} = {list(st)}: give [driver teeth, driven teeth]')
            for name, z in zip(('driver', 'driven'), st):
                if isinstance(z, bool) or int(z) != z or z < 8:
                    label = f'z{2 * s + (1 if name == "driver" else 2)}'
                    raise RigConfigError('gearbox',
                                         f'teeth {label} = {z}: a spur gear needs an integer >= '
                                         '8 teeth (below ~17 teeth it undercuts; 8 is the hard '
                                         'floor here)')
        object.__setattr__(self, 'stages', tuple((int(a), int(b)) for a, b in stages))
        n = len(stages) + 1
        if not (isinstance(self.monitored_shaft, int) and 0 <= self.monitored_shaft < n):
            raise RigConfigError('gearbox',
                                 f'monitored shaft {self.monitored_shaft!r}: give a shaft index '
                                 f'0..{n - 1} (0 = motor shaft)')
        names = (tuple(self.shaft_names)
                 or DEFAULT_SHAFT_NAMES.get(n, tuple(f'shaft_{i}' for i in range(n))))
        if len(names) != n or len(set(names)) != n:
            raise RigConfigError('gearbox',
                                 f'shaft names {list(names)}: give {n} different names, one '
                                 'per shaft')
        object.__setattr__(self, 'shaft_names', names)

    @classmethod
    def from_teeth(cls, teeth: Sequence[int], monitored_shaft: Optional[int] = None) -> 'Gearbox':
        """The drivetrain of the flat teeth list ``[z1, z2, z3, z4, ...]`` (pairs = stages).

        ``monitored_shaft`` None: shaft 1 when there is a stage (the seed: z2/z1 = motor/shaft),
        else the motor shaft.

        Raises
        ------
        RigConfigError
            Field ``gearbox``: an odd number of counts, or a count that is not an integer >= 8.
        """
        teeth = list(teeth)
        if len(teeth) % 2 or len(teeth) > 8:
            raise RigConfigError('gearbox',
                                 f'{teeth}: give the teeth of each stage as pairs '
                                 '[z1, z2, z3, z4] (driver, driven; up to 4 stages), or none '
                                 'for a direct drive')
        stages = tuple((teeth[i], teeth[i + 1]) for i in range(0, len(teeth), 2))
        return cls(stages, (1 if stages else 0) if monitored_shaft is None else monitored_shaft)

    @property
    def teeth(self) -> tuple:
        """(z1, z2, z3, z4, ...): the stages' teeth, flat."""
        return tuple(z for st in self.stages for z in st)

    def ratio_mismatch(self, ratio_to_motor: float, rtol: float = 1e-6):
        """Why a received shaft/motor speed ratio disagrees with this drivetrain, or None.

        Parameters
        ----------
        ratio_to_motor : float
            ``ShaftState.ratio_to_motor``: monitored shaft speed / motor speed (= z1 / z2 in
            the seed); 0 means the publisher did not state it (accepted).
        rtol : float
            Relative tolerance (the publisher computes it in floating point).
        """
        expected = 1.0 / self.motor_ratio
        if ratio_to_motor == 0.0 or abs(ratio_to_motor / expected - 1.0) <= rtol:
            return None
        return (f'shaft_state says shaft/motor = {ratio_to_motor:.6g} (motor/shaft '
                f'{1.0 / ratio_to_motor if ratio_to_motor else float("inf"):.6g}), but the '
                f'gearbox {list(self.teeth)} gives shaft/motor = {expected:.6g} (motor/shaft '
                f'{self.motor_ratio:.6g})')

    @property
    def motor_ratio(self) -> float:
        """Motor speed / monitored shaft speed."""
        return self.shaft_orders()[self.shaft_names[0]]

    @property
    def first_stage_ratio(self) -> float:
        """Speed of shaft 0 / shaft 1 (z2/z1); 1 for a direct drive."""
        return self.stages[0][1] / self.stages[0][0] if self.stages else 1.0

    def shaft_orders(self) -> dict:
        """Speed of each shaft as a multiple of the monitored shaft speed, by name."""
        m = self.monitored_shaft
        orders = []
        for i in range(len(self.stages) + 1):
            r = 1.0
            for s in range(min(i, m), max(i, m)):
                r *= self.stages[s][1] / self.stages[s][0]
            orders.append(r if i <= m else 1.0 / r)
        return dict(zip(self.shaft_names, orders))

    def mesh_orders(self) -> tuple:
        """Gear-mesh frequency of each stage as a multiple of the monitored shaft speed
        (``z_driver f_driver = z_driven f_driven``, from the side nearer the monitored shaft)."""
        o = list(self.shaft_orders().values())
        return tuple(float(b) * o[s + 1] if s < self.monitored_shaft else float(a) * o[s]
                     for s, (a, b) in enumerate(self.stages))


def drivetrain_vibration(theta_rad, speed_rad_s, gearbox: Gearbox, shaft_1x_m_s2: Sequence[float],
                         shaft_harmonics: int, mesh_m_s2: Sequence[float], mesh_harmonics: int,
                         mesh_modulation: float, reference_speed_rad_s: float,
                         phases_rad: np.ndarray) -> np.ndarray:
    """Housing acceleration from shaft harmonics and gear meshes, per sample.

    Parameters
    ----------
    theta_rad : (n,) ndarray
        Unwrapped angle of the monitored shaft at each sample [rad].
    speed_rad_s : (n,) ndarray
        Monitored shaft speed at each sample [rad/s] (for the ``(w/w_ref)**2`` scaling).
    gearbox : Gearbox
        Teeth counts.
    shaft_1x_m_s2 : floats, one per shaft
        Amplitude [m/s^2, peak] of the 1x line of each shaft (seed: input, intermediate,
        output) at the reference speed; harmonic ``h`` has amplitude ``1x / h``.
    shaft_harmonics : int
        Number of harmonics per shaft (>= 0).
    mesh_m_s2 : floats, one per stage
        Amplitude [m/s^2, peak] of the first mesh harmonic of each stage at the reference
        speed; harmonic ``h`` has ``1/h`` of it.
    mesh_harmonics : int
        Number of mesh harmonics per stage (>= 0).
    mesh_modulation : float
        Depth of the amplitude modulation of each mesh by each of its two shafts (0..0.5).
    reference_speed_rad_s : float
        Monitored shaft speed at which the amplitudes are given [rad/s].
    phases_rad : ndarray
        Fixed random phases, at least :func:`number_of_phases` values.

    Returns
    -------
    (n, 3) ndarray
        Acceleration [m/s^2] along x (horizontal), y (vertical), z (axial).
    """
    theta = np.asarray(theta_rad, dtype=float)
    scale = (np.asarray(speed_rad_s, dtype=float) / reference_speed_rad_s) ** 2
    table = drivetrain_table(gearbox, shaft_1x_m_s2, shaft_harmonics, mesh_m_s2, mesh_harmonics,
                             phases_rad)
    out = np.empty((theta.size, 3))
    if theta.size:
        theta0 = float(theta[0])
        drivetrain_lines(theta0, theta - theta0, scale, *table, mesh_modulation,
                         SHAFT_AXIAL_SHARE, out)
    return out


def drivetrain_table(gearbox: Gearbox, shaft_1x_m_s2: Sequence[float], shaft_harmonics: int,
                     mesh_m_s2: Sequence[float], mesh_harmonics: int,
                     phases_rad: np.ndarray) -> tuple:
    """The lines of :func:`drivetrain_vibration` as arrays for :func:`.kernels.drivetrain_lines`.

    Each line is Re / Im of ``c_h z^h`` with ``z = exp(i order theta)`` and
    ``c_h = a_h exp(i phase_h)``: one complex exponential per shaft and mesh, the harmonics by
    Horner's rule (no sine per harmonic).

    Returns
    -------
    orders : (n_shafts + n_stages,) ndarray
        Speed of each shaft, then each mesh frequency, as multiples of the monitored shaft
        speed.
    coef : (n_shafts + n_stages, max(shaft_harmonics, mesh_harmonics)) complex ndarray
        ``c_h`` [m/s^2] of harmonic ``h`` in column ``h - 1`` (zero beyond a line's harmonics).
    mesh_shafts : (n_stages, 2) int ndarray
        The shafts (rows of ``orders``) of each mesh, whose speeds modulate it.
    mesh_dirs : (n_stages, 3) ndarray
        :data:`MESH_DIRECTIONS` of each stage.
    """
    orders = gearbox.shaft_orders()
    n_shafts, n_stages = len(orders), len(gearbox.stages)
    coef = np.zeros((n_shafts + n_stages, max(shaft_harmonics, mesh_harmonics, 0)), dtype=complex)
    k = 0
    for s in range(n_shafts):
        for h in range(1, shaft_harmonics + 1):
            coef[s, h - 1] = shaft_1x_m_s2[s] / h * np.exp(1j * phases_rad[k + h - 1])
        k += shaft_harmonics
    for st in range(n_stages):
        for h in range(1, mesh_harmonics + 1):
            coef[n_shafts + st, h - 1] = mesh_m_s2[st] / h * np.exp(1j * phases_rad[k + h - 1])
        k += mesh_harmonics
    line_orders = np.array(list(orders.values()) + list(gearbox.mesh_orders()))
    mesh_shafts = np.array([[st, st + 1] for st in range(n_stages)],
                           dtype=np.int64).reshape(n_stages, 2)
    mesh_dirs = np.array([MESH_DIRECTIONS[st % 2] for st in range(n_stages)]).reshape(n_stages, 3)
    return line_orders, coef, mesh_shafts, mesh_dirs


def number_of_phases(shaft_harmonics: int, mesh_harmonics: int,
                     gearbox: Optional[Gearbox] = None) -> int:
    """How many fixed phases :func:`drivetrain_vibration` needs (``gearbox`` None: the seed's)."""
    g = gearbox or Gearbox()
    return len(g.stages + (0,)) * shaft_harmonics + len(g.stages) * mesh_harmonics
