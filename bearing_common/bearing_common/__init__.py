"""bearing_common: the leaf package every other package of the rig depends on.

Modules
-------
catalog   the bearing catalog and the kinematic fault frequencies (no ROS)
units     SI units and constants: standard gravity, rpm <-> rad/s, ns <-> s (no ROS)
errors    CatalogError, ParameterError
node      node helpers: declare, parameter errors, message types, stamps, run_node (rclpy)
"""

from .catalog import FAULT_TYPES, Bearing, bearing_names, bpfo_hz, load_bearing
from .errors import CatalogError, ParameterError

__all__ = ['FAULT_TYPES', 'Bearing', 'CatalogError', 'ParameterError', 'bearing_names', 'bpfo_hz',
           'load_bearing']
