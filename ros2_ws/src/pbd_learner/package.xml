<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pbd_learner</name>
  <version>0.1.0</version>
  <description>Incremental feature set refinement for programming by demonstration: a plain-Python learning library, the learner node and its commands of the pbd tool.</description>
  <maintainer email="pbd@example.org">PbD maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>pbd_msgs</exec_depend>
  <exec_depend>pbd_tools</exec_depend>
  <!-- used at run time through pbd_tools (parameter descriptors, message data, interface
       look-up) by the learner node and the commands -->
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rosidl_parser</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
