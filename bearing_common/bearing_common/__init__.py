"""bearing_common: the leaf package every other package of the rig depends on.

Modules
-------
catalog   the bearing catalog, the kinematic fault frequencies, the health conditions (no ROS)
units     SI units and constants: standard gravity, rpm <-> rad/s, ns <-> s, inch, lbf, hp (no ROS)
errors    CatalogError, ParameterError
status    REP-107 statuses as plain data, the rig's hardware_id, the DiagnosticArray of a list
          of them
node      node helpers: Param tables, declare_all, QoS matching, parameter errors, message types,
          stamps, run_node (rclpy)
"""

from .catalog import CONDITIONS, FAULT_TYPES, Bearing, bearing_names, bpfo_hz, load_bearing
from .errors import CatalogError, ParameterError

__all__ = ['CONDITIONS', 'FAULT_TYPES', 'Bearing', 'CatalogError', 'ParameterError',
           'bearing_names', 'bpfo_hz', 'load_bearing']
