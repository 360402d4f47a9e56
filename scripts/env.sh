# Source me: the project venv, the ROS 2 wheels' prefix and (unless --no-workspace) the
# colcon workspace, so that `ros2 run`-style entry points, rclpy and hilare_msgs import.
_hilare_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_hilare_venv="${HILARE_VENV:-$_hilare_root/.venv}"
# shellcheck disable=SC1091
source "$_hilare_venv/bin/activate"
# The wheels install their ament index and CMake configs under the venv prefix.
export AMENT_PREFIX_PATH="$_hilare_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$_hilare_venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export COLCON_HOME="$_hilare_root/.colcon"
mkdir -p "$_hilare_root/log"
if [ "${1:-}" != "--no-workspace" ] && [ -f "$_hilare_root/install/local_setup.bash" ]; then
  # colcon's setup files read unset variables: relax `set -u` while sourcing them.
  case $- in *u*) _hilare_nounset=1; set +u ;; *) _hilare_nounset=0 ;; esac
  # shellcheck disable=SC1091
  source "$_hilare_root/install/local_setup.bash"
  [ "$_hilare_nounset" = 1 ] && set -u
  unset _hilare_nounset
fi
unset _hilare_root _hilare_venv
