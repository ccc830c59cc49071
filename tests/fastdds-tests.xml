<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS settings of the test sessions (tests/conftest.py names this file in
  FASTRTPS_DEFAULT_PROFILES_FILE unless one is named already; every node a test starts
  inherits it). One change from Fast DDS's defaults: a participant announces itself every
  250 ms instead of every 3 s. A new participant often learns of the existing ones only at
  their next periodic announcement (pbd_tools/discovery.py), so a test that starts a node
  and waits for it waited 0-3 s per start, about 2 s typically; with this, 0-0.25 s. The
  lease (20 s) stays the default, so a process starved of CPU on a loaded machine is not
  taken for dead. Users keep Fast DDS's defaults: nothing in the product reads this file.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="pbd_tests" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>250000000</nanosec>
          </leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
