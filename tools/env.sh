# Source this file to get the suite's environment in a shell:
#   . tools/env.sh
# It activates .venv, adds the ROS 2 wheels' prefix (when ROS 2 comes from PyPI) and
# sources the workspace install space, as `source install/setup.bash` does on a ROS box.
# Works under `set -u` (nounset) too: the venv's and colcon's setup scripts read variables
# that may be unset, so nounset is switched off while they run and restored afterwards.
case $- in *u*) _bearing_nounset=1; set +u;; *) _bearing_nounset=;; esac
_bearing_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
_bearing_venv="${VENV:-$_bearing_root/.venv}"
if [ ! -f "$_bearing_root/ros_ws/.build-stamp" ] || [ ! -f "$_bearing_venv/.stamps/mode" ]; then
  echo "tools/env.sh: the workspace is not built yet; run 'make build' first" >&2
  [ -n "$_bearing_nounset" ] && set -u
  unset _bearing_root _bearing_venv _bearing_nounset
  return 1 2>/dev/null || exit 1
fi
. "$_bearing_venv/bin/activate"
if [ "$(cat "$_bearing_venv/.stamps/mode")" = wheels ]; then
  case ":${AMENT_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *)
    export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}";;
  esac
fi
. "$_bearing_root/ros_ws/install/setup.sh"
export PATH="$_bearing_root/tools/bin:$PATH"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export BEARING_RIG_ROOT="$_bearing_root"
# Fast DDS profile of the rig: a 16 MiB shared-memory segment and a 100 ms heartbeat, so a
# burst of large spectra is neither dropped nor repaired seconds late (docs/bags.md).
export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$_bearing_root/bearing_bag/bearing_bag/fastdds_no_loss.xml}"
[ -n "$_bearing_nounset" ] && set -u
unset _bearing_root _bearing_venv _bearing_nounset
