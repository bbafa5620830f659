"""The physics between the fakes: the fake UR tool pushes the object that fake Motive sees.

`CellPhysics` is a thread that, at `rate_hz`, reads the fake controller's TCP pose and
velocity (base frame), puts them in the table frame with the calibration's transforms
(`tamp_ur5_driver.kinematics.tool_state`, as the driver does), sets the planar gripper of
a MuJoCo world built from the same scene (`tamp_planner.world.World`) kinematically there
(qpos and qvel of its x, y and yaw joints), steps `mujoco.mj_step` at the model's timestep
to keep pace with wall time, and writes every object's pose, in Motive's frame, into the
fake NatNet server's rigid bodies. No process noise: the object moves as the physics says.
"""

from __future__ import annotations

import threading
import time

import mujoco
import numpy as np

from tamp_planner.scene import Scene
from tamp_planner.world import World
from tamp_ur5_driver.calibration import Calibration
from tamp_ur5_driver.geometry import Transform
from tamp_ur5_driver.kinematics import tool_state

from ._net import Closing
from .natnet_server import FakeNatNetServer
from .ur_controller import FakeURController

MAX_STEPS_PER_CYCLE = 20  #: physics steps caught up in one cycle at most; beyond: time slips


class CellPhysics(Closing):
    """Couples a FakeURController and a FakeNatNetServer through a MuJoCo world of `scene`.
    Use as a context manager, or call close()."""

    def __init__(self, ur: FakeURController, motive: FakeNatNetServer, scene: Scene,
                 cal: Calibration, rate_hz: float = 200.0) -> None:
        self.ur, self.motive, self.cal = ur, motive, cal
        self.world = World(scene)
        self.period = 1.0 / rate_hz
        self.dt = float(self.world.model.opt.timestep)
        self.mocap_from_table = cal.table_from_mocap.inverse()
        self.lock = threading.Lock()
        self.steps = 0  #: physics steps taken
        self.slipped_s = 0.0  #: wall time the physics fell behind and skipped
        self._objects = [(name, self.world.model.body(name).id)
                         for name in self.world.object_names]
        ix = self.world.index
        self._grip_qpos, self._grip_dof = ix.grip_qpos[:3], ix.grip_dof[:3]
        self._sync_gripper()
        mujoco.mj_forward(self.world.model, self.world.data)
        self._publish()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="cell-physics", daemon=True)
        self._thread.start()

    def close(self) -> None:
        """Stop the physics thread."""
        self._stop.set()
        self._thread.join(timeout=2.0)

    def object_pose(self, name: str) -> np.ndarray:
        """[x, y, yaw] of an object in the table frame, now."""
        with self.lock:
            return self.world.object_pose_now(name)

    def gripper_pose(self) -> np.ndarray:
        """[x, y, yaw, finger] of the simulated gripper, now."""
        with self.lock:
            return self.world.gripper_pose_now()

    # --- the loop ----------------------------------------------------------------------
    def _run(self) -> None:
        t_sim = time.monotonic()  #: wall time the physics has reached
        while not self._stop.is_set():
            now = time.monotonic()
            n = int((now - t_sim) / self.dt)
            if n > MAX_STEPS_PER_CYCLE:  # starved: do not race to catch up
                self.slipped_s += (n - MAX_STEPS_PER_CYCLE) * self.dt
                t_sim += (n - MAX_STEPS_PER_CYCLE) * self.dt
                n = MAX_STEPS_PER_CYCLE
            if n > 0:
                with self.lock:
                    for _ in range(n):
                        self._sync_gripper()
                        mujoco.mj_step(self.world.model, self.world.data)
                    self.steps += n
                t_sim += n * self.dt
                self._publish()
            self._stop.wait(max(0.0, self.period - (time.monotonic() - now)))

    def _sync_gripper(self) -> None:
        """The gripper's planar joints at the TCP's table pose, moving at its velocity."""
        tool = tool_state(self.cal, self.ur.tool_pose(), self.ur.tool_velocity())
        data = self.world.data
        data.qpos[self._grip_qpos] = tool.x, tool.y, tool.yaw
        data.qvel[self._grip_dof] = tool.velocity
        data.ctrl[:3] = tool.velocity  # the velocity actuators agree: no drag on the joints

    def _publish(self) -> None:
        """Every object's pose into Motive, in Motive's frame."""
        data = self.world.data
        bodies = {}
        for name, body_id in self._objects:
            w, x, y, z = data.xquat[body_id]
            table_from_body = Transform.from_quat(data.xpos[body_id].copy(), (x, y, z, w))
            mocap_from_body = self.mocap_from_table @ table_from_body
            bodies[name] = (tuple(mocap_from_body.translation.tolist()), mocap_from_body.quat())
        with self.motive.lock:
            self.motive.bodies.update(bodies)
