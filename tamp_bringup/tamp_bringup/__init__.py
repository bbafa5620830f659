"""Bringing the stack up and its recordings: bringup (one episode or a batch), the MCAP
recorder, the recording check, replay, snapshots and video, the batch report, the preview.

Console scripts: tamp-bringup, tamp-record, tamp-recording-check, tamp-replay,
tamp-snapshots, tamp-soak-report; `bringup_scripts/*.py` run the same mains. Only bringup,
the recorder and replay import rclpy, lazily or in their own modules; mcap_profile,
recording_check and snapshots are ROS-free.
"""
