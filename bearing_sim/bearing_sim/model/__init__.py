"""Physics-based model of a rolling-element bearing (no ROS imports).

``BearingModel(ModelConfig(...)).advance(n, speed_t_s, speed_rad_s)`` streams the outer
ring (housing) acceleration block after block; see docs/model.md.
"""

from .bearing_model import BearingBlock, BearingModel
from .config import DEFECT_KINDS, INTEGRATORS, MODES, Defect, ModelConfig, ModelDivergedError

__all__ = ['BearingBlock', 'BearingModel', 'Defect', 'ModelConfig', 'ModelDivergedError',
           'DEFECT_KINDS', 'INTEGRATORS', 'MODES']
