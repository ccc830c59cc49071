#!/bin/bash
# Source the system ROS and the built workspace, then run the command given to docker run.
# With no command, or only name:=value launch arguments, run one scripted teaching run,
# `ros2 run pbd_sim teach ARGS`: its exit status, which docker run returns, is the
# instructor's (0 when the robot learned the task), unlike `ros2 launch`, which returns 0.
set -e
source /opt/ros/jazzy/setup.bash
source /ws/install/setup.bash
if [ $# -eq 0 ] || [[ "$1" == *:=* ]]; then
  exec ros2 run pbd_sim teach "$@"
fi
exec "$@"
