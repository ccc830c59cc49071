# The workspace on a full ROS 2 Jazzy install (the ros:jazzy image), built with the
# system's ROS instead of the PyPI wheels. Not built in this project's CI: the machines
# it runs on have no Docker engine.
#
#   docker build -f docker/Dockerfile -t pbd .
#   docker run --rm -it pbd ros2 launch pbd_sim teach.launch.yaml
#   docker run --rm -it pbd bash -c 'ros2 launch pbd_sim teach.launch.yaml & sleep 20; ros2 topic echo /pbd/model --once'
FROM ros:jazzy

# pybullet, rosbags and scikit-feature are not packaged for apt; pip installs them
# beside the system Python (PEP 668 is overridden inside this image only).
RUN apt-get update && apt-get install -y --no-install-recommends \
        python3-pip python3-numpy python3-scipy python3-matplotlib python3-yaml \
        python3-pytest python3-sklearn ros-jazzy-rosbag2-storage-mcap \
    && rm -rf /var/lib/apt/lists/* \
    && pip3 install --break-system-packages pybullet==3.2.7 rosbags==0.11.9

WORKDIR /ws
COPY ros2_ws/src src
RUN . /opt/ros/jazzy/setup.sh && colcon build --event-handlers console_direct-

COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["ros2", "launch", "pbd_sim", "teach.launch.yaml"]
