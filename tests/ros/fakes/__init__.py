"""Loopback protocol fakes of the real cell, for tests without hardware.

Each fake speaks the real wire protocol on this test run's own loopback address only
(`_net.HOST`, 127.x.y.z: two runs on one machine never collide), so that the real client
libraries run unchanged against it:

- `ur_controller.FakeURController`: a UR CB3 controller (PolyScope 3.15): RTDE on 30004,
  the script interface ur_rtde uploads its control script to (30003, and 30002), the
  dashboard server on 29999, and an emulation of ur_rtde's control script (the RTDE
  register handshake, speedl, speed_stop, the RTDE watchdog) over a kinematic tool.
- `robotiq.FakeRobotiq`: the Robotiq URCap gripper socket (ASCII SET/GET on 63352).
- `natnet_server.FakeNatNetServer`: a Motive NatNet 3.1 server in unicast mode.
"""
