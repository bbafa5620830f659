"""UR5 (ur_rtde), Robotiq gripper and OptiTrack (NatNet) behind the sim bridge topics."""
