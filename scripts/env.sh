# Source this file to use the project's venv and built workspace in a shell:
#   source scripts/env.sh
# It is what ./pbd and the Makefile do before running anything.
_pbd_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_pbd_venv="${PBD_VENV:-$_pbd_root/.venv}"
# shellcheck disable=SC1091
source "$_pbd_venv/bin/activate"
export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:+$AMENT_PREFIX_PATH:}$_pbd_venv"
export CMAKE_PREFIX_PATH="${CMAKE_PREFIX_PATH:+$CMAKE_PREFIX_PATH:}$_pbd_venv"
# colcon's setup scripts read unset variables; relax nounset while sourcing them.
_pbd_u=$(set +o | grep nounset); set +u
# shellcheck disable=SC1091
source "$_pbd_root/ros2_ws/install/setup.bash"
eval "$_pbd_u"
# Keep DDS discovery on this machine unless the user says otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
unset _pbd_root _pbd_venv _pbd_u
