"""Two-stage spur gearbox kinematics and the periodic vibration it puts on the bearing housing.

Shafts (SpectraQuest Gearbox Prognostics Simulator, seed section 3): ``input`` (driven by
the motor) carries pinion z1; ``intermediate`` (the monitored bearing's shaft) carries
gear z2 and pinion z3; ``output`` carries gear z4. Speed ratios::

    motor / intermediate = z2 / z1   (first stage, 5/2 in the seed)
    intermediate / output = z4 / z3  (second stage)

Gear-mesh frequencies: ``f_mesh1 = z1 f_input = z2 f_intermediate``,
``f_mesh2 = z3 f_intermediate = z4 f_output``.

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
from typing import Sequence

import numpy as np

from .errors import RigConfigError
from .kernels import drivetrain_lines

SHAFTS = ('input', 'intermediate', 'output')

#: Direction cosines (x horizontal, y vertical, z axial) of the gear-mesh force of each
#: stage at the monitored housing: along the line of action of a 20 deg pressure-angle
#: spur mesh; spur gears put almost nothing axially (5 % from misalignment).
MESH_DIRECTIONS = (
    (math.cos(math.radians(20.0)), math.sin(math.radians(20.0)), 0.05),
    (math.cos(math.radians(160.0)), math.sin(math.radians(160.0)), 0.05),
)
#: Share of a shaft harmonic seen axially (misalignment couples radial run-out into z).
SHAFT_AXIAL_SHARE = 0.3


@dataclass(frozen=True)
class Gearbox:
    """Teeth counts of the two spur stages.

    Parameters
    ----------
    z1, z2 : int
        Teeth of the first-stage pinion (input shaft) and gear (intermediate shaft).
    z3, z4 : int
        Teeth of the second-stage pinion (intermediate shaft) and gear (output shaft).
    """

    z1: int = 32
    z2: int = 80
    z3: int = 48
    z4: int = 72

    def __post_init__(self):
        for name in ('z1', 'z2', 'z3', 'z4'):
            z = getattr(self, name)
            if int(z) != z or z < 8:
                raise RigConfigError('gearbox', f'teeth {name} = {z}: a spur gear needs an integer >= 8 teeth '
                                     '(below ~17 teeth it undercuts; 8 is the hard floor here)')

    @classmethod
    def from_teeth(cls, teeth: Sequence[int]) -> 'Gearbox':
        """The gearbox of teeth counts ``[z1, z2, z3, z4]``.

        Raises
        ------
        RigConfigError
            Field ``gearbox``: not 4 counts, or a count that is not an integer >= 8.
        """
        teeth = list(teeth)
        if len(teeth) != 4:
            raise RigConfigError('gearbox', f'{teeth}: give 4 teeth counts [z1, z2, z3, z4]')
        return cls(*teeth)

    @property
    def teeth(self) -> tuple:
        """(z1, z2, z3, z4)."""
        return (self.z1, self.z2, self.z3, self.z4)

    def ratio_mismatch(self, ratio_to_motor: float, rtol: float = 1e-6):
        """Why a received shaft/motor speed ratio disagrees with this gearbox, or None.

        Parameters
        ----------
        ratio_to_motor : float
            ``ShaftState.ratio_to_motor``: monitored shaft speed / motor speed (= z1 / z2);
            0 means the publisher did not state it (accepted).
        rtol : float
            Relative tolerance (the publisher computes it in floating point).
        """
        expected = self.z1 / self.z2
        if ratio_to_motor == 0.0 or abs(ratio_to_motor / expected - 1.0) <= rtol:
            return None
        return (f'shaft_state says shaft/motor = {ratio_to_motor:.6g} (motor/shaft '
                f'{1.0 / ratio_to_motor if ratio_to_motor else float("inf"):.6g}), but the gearbox '
                f'{list(self.teeth)} gives z1/z2 = {expected:.6g} (motor/shaft {self.first_stage_ratio:.6g})')

    @property
    def first_stage_ratio(self) -> float:
        """Motor (input) speed / intermediate shaft speed."""
        return self.z2 / self.z1

    @property
    def second_stage_ratio(self) -> float:
        """Intermediate shaft speed / output shaft speed."""
        return self.z4 / self.z3

    def shaft_orders(self) -> dict:
        """Speed of each shaft as a multiple of the intermediate (monitored) shaft speed."""
        return {'input': self.first_stage_ratio, 'intermediate': 1.0, 'output': 1.0 / self.second_stage_ratio}

    def mesh_orders(self) -> tuple:
        """Gear-mesh frequencies of stage 1 and 2 as multiples of the intermediate shaft speed."""
        return (float(self.z2), float(self.z3))


def drivetrain_vibration(theta_rad, speed_rad_s, gearbox: Gearbox, shaft_1x_m_s2: Sequence[float],
                         shaft_harmonics: int, mesh_m_s2: Sequence[float], mesh_harmonics: int,
                         mesh_modulation: float, reference_speed_rad_s: float,
                         phases_rad: np.ndarray) -> np.ndarray:
    """Housing acceleration from shaft harmonics and gear meshes, per sample.

    Parameters
    ----------
    theta_rad : (n,) ndarray
        Unwrapped angle of the intermediate shaft at each sample [rad].
    speed_rad_s : (n,) ndarray
        Intermediate shaft speed at each sample [rad/s] (for the ``(w/w_ref)**2`` scaling).
    gearbox : Gearbox
        Teeth counts.
    shaft_1x_m_s2 : 3 floats
        Amplitude [m/s^2, peak] of the 1x line of the input, intermediate and output shafts
        at the reference speed; harmonic ``h`` has amplitude ``1x / h``.
    shaft_harmonics : int
        Number of harmonics per shaft (>= 0).
    mesh_m_s2 : 2 floats
        Amplitude [m/s^2, peak] of the first mesh harmonic of stage 1 and 2 at the reference
        speed; harmonic ``h`` has ``1/h`` of it.
    mesh_harmonics : int
        Number of mesh harmonics per stage (>= 0).
    mesh_modulation : float
        Depth of the amplitude modulation of each mesh by each of its two shafts (0..0.5).
    reference_speed_rad_s : float
        Intermediate shaft speed at which the amplitudes are given [rad/s].
    phases_rad : ndarray
        Fixed random phases, at least ``3 * shaft_harmonics + 2 * mesh_harmonics`` values.

    Returns
    -------
    (n, 3) ndarray
        Acceleration [m/s^2] along x (horizontal), y (vertical), z (axial).
    """
    theta = np.asarray(theta_rad, dtype=float)
    scale = (np.asarray(speed_rad_s, dtype=float) / reference_speed_rad_s) ** 2
    table = drivetrain_table(gearbox, shaft_1x_m_s2, shaft_harmonics, mesh_m_s2, mesh_harmonics, phases_rad)
    out = np.empty((theta.size, 3))
    if theta.size:
        theta0 = float(theta[0])
        drivetrain_lines(theta0, theta - theta0, scale, *table, mesh_modulation, SHAFT_AXIAL_SHARE, out)
    return out


def drivetrain_table(gearbox: Gearbox, shaft_1x_m_s2: Sequence[float], shaft_harmonics: int,
                     mesh_m_s2: Sequence[float], mesh_harmonics: int, phases_rad: np.ndarray) -> tuple:
    """The lines of :func:`drivetrain_vibration` as arrays for :func:`.kernels.drivetrain_lines`.

    Each line is Re / Im of ``c_h z^h`` with ``z = exp(i order theta)`` and ``c_h = a_h exp(i phase_h)``:
    one complex exponential per shaft and mesh, the harmonics by Horner's rule (no sine per
    harmonic).

    Returns
    -------
    orders : (5,) ndarray
        Speed of the input, intermediate and output shaft, then of mesh 1 and 2, as multiples
        of the intermediate shaft speed.
    coef : (5, max(shaft_harmonics, mesh_harmonics)) complex ndarray
        ``c_h`` [m/s^2] of harmonic ``h`` in column ``h - 1`` (zero beyond a line's harmonics).
    mesh_shafts : (2, 2) int ndarray
        The shafts (rows of ``orders``) of each mesh, whose speeds modulate it.
    mesh_dirs : (2, 3) ndarray
        :data:`MESH_DIRECTIONS`.
    """
    orders = gearbox.shaft_orders()
    coef = np.zeros((len(SHAFTS) + 2, max(shaft_harmonics, mesh_harmonics, 0)), dtype=complex)
    k = 0
    for s in range(len(SHAFTS)):
        for h in range(1, shaft_harmonics + 1):
            coef[s, h - 1] = shaft_1x_m_s2[s] / h * np.exp(1j * phases_rad[k + h - 1])
        k += shaft_harmonics
    for st in range(2):
        for h in range(1, mesh_harmonics + 1):
            coef[len(SHAFTS) + st, h - 1] = mesh_m_s2[st] / h * np.exp(1j * phases_rad[k + h - 1])
        k += mesh_harmonics
    line_orders = np.array([orders[name] for name in SHAFTS] + list(gearbox.mesh_orders()))
    mesh_shafts = np.array([[SHAFTS.index(a), SHAFTS.index(b)] for a, b in
                            (('input', 'intermediate'), ('intermediate', 'output'))])
    return line_orders, coef, mesh_shafts, np.array(MESH_DIRECTIONS)


def number_of_phases(shaft_harmonics: int, mesh_harmonics: int) -> int:
    """How many fixed phases :func:`drivetrain_vibration` needs."""
    return 3 * shaft_harmonics + 2 * mesh_harmonics
