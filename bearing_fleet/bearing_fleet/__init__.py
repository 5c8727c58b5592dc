"""bearing_fleet: several emulated rigs started, watched and summarized as one fleet.

- :mod:`bearing_fleet.fleet_file`: the YAML fleet file (load, validate, node command lines);
  no ROS imports.
- :mod:`bearing_fleet.health`: per-rig summary of REP-107 statuses (pure functions, the
  logic of the ``fleet_monitor`` node and of the launcher's table); no ROS imports.
- ``fleet`` (:mod:`bearing_fleet.fleet`): the launcher executable.
- ``fleet_monitor`` (:mod:`bearing_fleet.fleet_monitor`): /diagnostics -> /diagnostics_agg.
"""

from bearing_fleet.errors import FleetFileError
from bearing_fleet.fleet_file import Fleet, NodeSpec, Rig, load_fleet, parse_fleet
from bearing_fleet.health import (
    RigSummary,
    StatusItem,
    StatusStore,
    format_table,
    rig_of,
    summarize,
)

__all__ = ['FleetFileError', 'Fleet', 'NodeSpec', 'Rig', 'load_fleet', 'parse_fleet',
           'RigSummary', 'StatusItem', 'StatusStore', 'format_table', 'rig_of', 'summarize']
