# The workspace on a full ROS 2 Jazzy install: the ros:jazzy image (Ubuntu 24.04, Python
# 3.12, NumPy 1.26 from apt), built with the system's ROS instead of the PyPI wheels.
#
# NOT BUILT HERE. The machines this project is developed and tested on have no Docker
# engine, so this file has never been built or run; docs/graph.md ("On a full ROS 2 Jazzy
# install, and Docker") says what was and was not tried.
#
#   docker build -f docker/Dockerfile -t pbd .     # compiles pybullet: see below
#   docker run --rm pbd                            # a scripted teaching run; its exit status
#   docker run --rm pbd strategy:=robust mistakes:=1 answer_questions:=true
#   docker run --rm -it pbd ros2 launch pbd_sim teach.launch.yaml
#
# `docker run` with no command, or with only name:=value arguments, runs
# `ros2 run pbd_sim teach ARGS` (docker/entrypoint.sh): non-zero when the robot did not learn.
FROM ros:jazzy

SHELL ["/bin/bash", "-o", "pipefail", "-c"]
# pip may install beside apt's Python inside this image only (PEP 668); rosdep's pip keys
# (python3-pybullet-pip, python3-rosbags-pip) need the same.
ENV PIP_BREAK_SYSTEM_PACKAGES=1 \
    PIP_NO_CACHE_DIR=1 \
    DEBIAN_FRONTEND=noninteractive

# A compiler and the Python headers first: pybullet is compiled from source below.
RUN apt-get update && apt-get install -y --no-install-recommends \
        build-essential python3-dev python3-pip \
    && rm -rf /var/lib/apt/lists/*

# pybullet 3.2.7 has no wheel for Python 3.12, so pip compiles it from its source
# distribution (Bullet's C++ and the pybullet module): by far the longest step of this
# build, with no output of its own. Measured here for the same source on Python 3.11
# (`pip wheel --no-binary pybullet pybullet==3.2.7`): 9.6 minutes on 2 cores shared with
# other work; fewer with more cores. Its own layer, so it is compiled once.
RUN echo "compiling pybullet 3.2.7 from source (no wheel for Python 3.12): about 10 minutes" \
    && time pip3 install pybullet==3.2.7 \
    && python3 -c "import pybullet; print('pybullet', pybullet.__file__)"

# What is not packaged for apt or has no rosdep key, at the versions requirements.txt pins,
# with their dependencies from apt where Ubuntu has them (so pip brings no second NumPy,
# SciPy or scikit-learn); the constraint keeps apt's NumPy whatever they ask for.
RUN apt-get update && apt-get install -y --no-install-recommends \
        python3-numpy python3-scipy python3-sklearn python3-pandas python3-tqdm \
        python3-termcolor python3-apsw python3-lz4 python3-ruamel.yaml \
        ros-jazzy-rosbag2-storage-mcap \
    && rm -rf /var/lib/apt/lists/* \
    && echo "numpy==$(python3 -c 'import numpy; print(numpy.__version__)')" > /tmp/numpy.txt \
    && pip3 install -c /tmp/numpy.txt rosbags==0.11.9 cleanlab==2.9.0 \
        dask==2026.8.0 distributed==2026.8.0

# Every other dependency from the package.xml files, as a ROS user installs them.
WORKDIR /ws
COPY ros2_ws/src src
RUN apt-get update \
    && rosdep update --rosdistro jazzy \
    && rosdep install --from-paths src --ignore-src --rosdistro jazzy -y \
    && rm -rf /var/lib/apt/lists/*

RUN source /opt/ros/jazzy/setup.bash && colcon build --event-handlers console_direct- \
    && python3 -c "import numpy; assert numpy.__version__.startswith('1.26'), numpy.__version__; print('numpy', numpy.__version__)"

COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD []
