<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pbd_tools</name>
  <version>0.1.0</version>
  <description>The pbd command line (an extensible core, like ros2cli) and the ROS 2 graph tools of the teaching graph: the names of its topics and services, launch, record, echo, discovery, and the shared main of its nodes.</description>
  <maintainer email="pbd@example.org">PbD maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rosidl_parser</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- pbd_tools.health: the nodes' status on /diagnostics and /pbd/status -->
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>pbd_msgs</exec_depend>
  <!-- tab completion of the pbd command -->
  <exec_depend>python3-argcomplete</exec_depend>
  <!-- rosbags (bag files without rosbag2) is not packaged for apt; rosdistro's key
       installs it with pip. -->
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
