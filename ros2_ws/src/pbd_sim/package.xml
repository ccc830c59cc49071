<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pbd_sim</name>
  <version>0.1.0</version>
  <description>The matching-task domain, a pybullet tabletop world with a Panda arm, and the world, observer, executor and instructor nodes.</description>
  <maintainer email="pbd@example.org">PbD maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>pbd_msgs</exec_depend>
  <exec_depend>pbd_learner</exec_depend>
  <exec_depend>pbd_tools</exec_depend>
  <!-- the nodes' parameter descriptors, through pbd_tools.parameters -->
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- progress bars of pbd experiment and pbd compare (pbd_sim.progress) -->
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-sklearn</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- OpenCV: the perception core (pbd_sim.perception) and its benchmark; Ubuntu 24.04's
       python3-opencv is 4.6, so the core uses no newer call (requirements.txt pins the
       opencv-python-headless wheel for the PyPI install) -->
  <exec_depend>python3-opencv</exec_depend>
  <!-- pybullet is not packaged for apt: rosdistro's key installs it with pip (on Python
       3.12, the Python of Ubuntu 24.04, pip compiles it from source; see docker/). -->
  <exec_depend>python3-pybullet-pip</exec_depend>
  <!-- cleanlab (a peer of the mistakes experiment, imported only there) has no
       rosdep key in rosdistro: pip install cleanlab==2.9.0 (requirements.txt). -->
  <!-- dask and distributed (the scheduler option of pbd compare and pbd experiment,
       imported only by pbd_sim.experiments.runner) have no rosdep key in rosdistro either: Debian and
       Ubuntu package them as python3-dask and python3-distributed, but at older versions
       than the pins, and every worker of a cluster needs the same versions:
       pip install dask==2026.8.0 distributed==2026.8.0 (requirements.txt). -->

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
