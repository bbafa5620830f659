"""A MuJoCo world built from a Scene with `mujoco.MjSpec`, and named accessors on it.

The gripper is planar: slide x, slide y and hinge yaw on one body (world-aligned slides,
so x/y velocities are in the table frame), plus a finger joint (both fingers, coupled by
an equality) for the clutter task. Each of the four joints has a velocity actuator, so a
control u = [vx, vy, yaw_rate, finger_rate] is a velocity command (m/s, rad/s, m/s).
Objects are free bodies. States are MuJoCo `mjSTATE_FULLPHYSICS` vectors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from .commands import NU
from .config import PhysicsConfig
from .scene import ObjectSpec, Scene
from .task import Task, task_of

__all__ = ["NU", "STATE_SPEC", "World", "quat_yaw"]
STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
# Collision bits: a geom's contype is its own kind, its conaffinity the kinds it touches.
_TABLE, _OBJECT, _GRIPPER = 1, 2, 4
_GRIPPER_Z = 0.025  #: height (m) of the gripper's centre above the table top
_OBJECT_RGBA = (0.85, 0.45, 0.15, 1.0)
_TARGET_RGBA = (0.15, 0.7, 0.25, 1.0)


def _box_inertia(obj: ObjectSpec) -> list[float]:
    """Principal moments (kg m^2) of a uniform box or cylinder about its centre."""
    m = obj.mass
    if obj.shape == "box":
        a, b, c = (2 * s for s in obj.size)
        return [m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12]
    r, h = obj.size[0], 2 * obj.size[1]
    side = m * (3 * r * r + h * h) / 12
    return [side, side, m * r * r / 2]


def _add_object(spec: mujoco.MjSpec, obj: ObjectSpec, highlight: bool,
                com: tuple[float, float] = (0.0, 0.0)) -> None:
    x, y, yaw = obj.pose
    body = spec.worldbody.add_body(
        name=obj.name, pos=[x, y, obj.half_height],
        quat=[math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)],
    )
    body.add_freejoint(name=f"{obj.name}_free")
    geom_type = mujoco.mjtGeom.mjGEOM_BOX if obj.shape == "box" else mujoco.mjtGeom.mjGEOM_CYLINDER
    size = list(obj.size) + [0.0] * (3 - len(obj.size))
    rgba = obj.rgba or (_TARGET_RGBA if highlight else _OBJECT_RGBA)
    body.add_geom(name=f"{obj.name}_geom", type=geom_type, size=size, mass=obj.mass,
                  friction=[obj.friction, 0.005, 0.0001], rgba=list(rgba),
                  contype=_OBJECT, conaffinity=_TABLE | _OBJECT | _GRIPPER)
    if com != (0.0, 0.0):  # the mass centre off the shape's centre (an execution world)
        body.explicitinertial = True
        body.mass = obj.mass
        body.ipos = [com[0], com[1], 0.0]
        body.inertia = _box_inertia(obj)


def _add_gripper(spec: mujoco.MjSpec, scene: Scene, physics: PhysicsConfig) -> None:
    g = scene.gripper
    body = spec.worldbody.add_body(name="gripper", pos=[0.0, 0.0, _GRIPPER_Z])
    slide, hinge = mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE
    body.add_joint(name="gripper_x", type=slide, axis=[1, 0, 0], armature=0.01)
    body.add_joint(name="gripper_y", type=slide, axis=[0, 1, 0], armature=0.01)
    body.add_joint(name="gripper_yaw", type=hinge, axis=[0, 0, 1], armature=0.001)
    common = dict(type=mujoco.mjtGeom.mjGEOM_BOX, contype=_GRIPPER, conaffinity=_OBJECT,
                  friction=[physics.gripper_friction, 0.005, 0.0001], rgba=[0.3, 0.3, 0.35, 1])
    body.add_geom(name="palm", size=list(g.palm), mass=g.mass, **common)
    fy = g.palm[1] + g.finger[1]
    for side, sign in (("left", -1.0), ("right", 1.0)):
        finger = body.add_body(name=f"finger_{side}", pos=[sign * g.finger[0], fy, 0.0])
        finger.add_joint(name=f"finger_{side}_joint", type=slide, axis=[sign, 0, 0],
                         range=[0.0, g.max_opening], armature=0.01, damping=10.0)
        finger.add_geom(name=f"finger_{side}_geom", size=list(g.finger), mass=0.1, **common)
    # the right finger follows the left through an equality; damping keeps it from ringing
    # (stiff: at the default 0.02 s a squeezed target pushed the right finger 17 mm wide)
    eq = spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, objtype=mujoco.mjtObj.mjOBJ_JOINT,
                           name1="finger_right_joint", name2="finger_left_joint",
                           data=[0, 1, 0, 0, 0] + [0] * 7)
    eq.solref = [max(0.01, 2 * physics.timestep), 1.0]
    for joint in ("gripper_x", "gripper_y", "gripper_yaw", "finger_left_joint"):
        act = spec.add_actuator(name=f"v_{joint}", target=joint,
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        kv = physics.gripper_kv * (0.05 if joint == "gripper_yaw" else 1.0)
        act.set_to_velocity(kv=kv)


def build_spec(scene: Scene, physics: PhysicsConfig,
               com_offsets: tuple[tuple[float, float], ...] = ()) -> mujoco.MjSpec:
    """The MjSpec of a scene: table rectangles, free objects, planar gripper, goal marker
    (push tasks). com_offsets: each object's planar centre-of-mass offset (m) in its frame
    (an execution world's; default none)."""
    spec = mujoco.MjSpec()
    spec.modelname = scene.name
    spec.option.timestep = physics.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.iterations = physics.solver_iterations
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    t = scene.table.thickness
    for i, r in enumerate(scene.table.rects):
        spec.worldbody.add_geom(
            name=f"table_{i}", type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[r.size[0] / 2, r.size[1] / 2, t / 2], pos=[r.center[0], r.center[1], -t / 2],
            friction=[physics.table_friction, 0.005, 0.0001], rgba=[0.75, 0.7, 0.6, 1],
            contype=_TABLE, conaffinity=_OBJECT,
        )
    if scene.goal is not None:
        gx, gy = scene.goal.center
        spec.worldbody.add_geom(name="goal", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                                size=[scene.goal.radius, 0.0005, 0], pos=[gx, gy, 0.0005],
                                rgba=[0.9, 0.1, 0.1, 0.35], contype=0, conaffinity=0, group=2)
    offsets = com_offsets or ((0.0, 0.0),) * len(scene.objects)
    for obj, com in zip(scene.objects, offsets, strict=True):  # a target among others: green
        _add_object(spec, obj, obj.target and len(scene.objects) > 1, tuple(com))
    _add_gripper(spec, scene, physics)
    spec.worldbody.add_light(pos=[0, 0, 1.5], dir=[0, 0, -1])
    return spec


@dataclass(frozen=True)
class StateIndex:
    """Where things sit inside a FULLPHYSICS state vector (time, qpos, qvel, act, ...)."""

    nstate: int
    qpos0: int  #: offset of qpos
    qvel0: int  #: offset of qvel
    obj_qpos: np.ndarray  #: (D,) qpos address of each object's free joint
    obj_dof: np.ndarray  #: (D,) dof address of each object's free joint
    grip_qpos: np.ndarray  #: (4,) qpos of gripper x, y, yaw, finger
    grip_dof: np.ndarray  #: (4,) dofs of gripper x, y, yaw, finger


def _state_index(model: mujoco.MjModel, names: list[str]) -> StateIndex:
    size = mujoco.mj_stateSize
    nt = size(model, mujoco.mjtState.mjSTATE_TIME)
    nq = size(model, mujoco.mjtState.mjSTATE_QPOS)
    jid = [model.joint(f"{n}_free").id for n in names]
    gj = [model.joint(n).id for n in ("gripper_x", "gripper_y", "gripper_yaw",
                                      "finger_left_joint")]
    return StateIndex(
        nstate=size(model, STATE_SPEC), qpos0=nt, qvel0=nt + nq,
        obj_qpos=np.array([model.jnt_qposadr[j] for j in jid], dtype=int),
        obj_dof=np.array([model.jnt_dofadr[j] for j in jid], dtype=int),
        grip_qpos=np.array([model.jnt_qposadr[j] for j in gj], dtype=int),
        grip_dof=np.array([model.jnt_dofadr[j] for j in gj], dtype=int),
    )


def quat_yaw(quat: np.ndarray) -> np.ndarray:
    """Yaw (rad) of (..., 4) quaternions [w, x, y, z] about the world z axis."""
    w, x, y, z = (quat[..., i] for i in range(4))
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


class World:
    """A compiled scene with named, vectorized accessors.

    Pose accessors take states of shape (..., nstate) and return arrays with the same
    leading shape; the `*_now` variants read the world's own MjData.
    """

    def __init__(self, scene: Scene, physics: PhysicsConfig | None = None,
                 com_offsets: tuple[tuple[float, float], ...] = ()) -> None:
        """physics: the MuJoCo settings; None takes the scene task's defaults. The model's
        timestep is physics.timestep, the one physics step of everything built on it.
        com_offsets: the objects' centre-of-mass offsets of an execution world (m)."""
        self.task: Task = task_of(scene)  #: the scene's task family, held once
        if physics is None:
            physics = self.task.config().physics
        self.scene = scene
        self.physics = physics
        self.spec = build_spec(scene, self.physics, com_offsets)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self.object_names = [o.name for o in scene.objects]
        self.target_index = scene.target_index
        self.index = _state_index(self.model, self.object_names)
        self.rest_z = np.array([o.half_height for o in scene.objects])  #: (D,) m
        self.footprint_radius = np.array([o.footprint_radius for o in scene.objects])  #: (D,) m
        self.reset()

    # --- state ------------------------------------------------------------------------
    def reset(self) -> None:
        """Put everything at the scene's start poses, at rest."""
        mujoco.mj_resetData(self.model, self.data)
        g = self.scene.gripper
        qpos = self.data.qpos
        qpos[self.index.grip_qpos] = [g.pose[0], g.pose[1], g.pose[2], g.opening]
        right = self.model.joint("finger_right_joint").qposadr[0]
        qpos[right] = g.opening
        mujoco.mj_forward(self.model, self.data)

    def get_state(self) -> np.ndarray:
        """The full physics state (nstate,) of the world's MjData."""
        state = np.empty(self.index.nstate)
        mujoco.mj_getState(self.model, self.data, state, STATE_SPEC)
        return state

    def set_state(self, state: np.ndarray) -> None:
        """Load a full physics state (nstate,) and recompute derived quantities."""
        mujoco.mj_setState(self.model, self.data, np.asarray(state, dtype=float), STATE_SPEC)
        mujoco.mj_forward(self.model, self.data)

    def with_poses(self, state: np.ndarray, objects: np.ndarray | None = None,
                   gripper: np.ndarray | None = None) -> np.ndarray:
        """A copy of `state` at rest with objects at (D, 3) [x, y, yaw] and gripper at
        [x, y, yaw(, finger)]; object heights stay as in `state`. Velocities are zeroed."""
        s = np.array(state, dtype=float)
        ix = self.index
        s[ix.qvel0: ix.qvel0 + self.model.nv] = 0.0
        if objects is not None:
            for adr, (x, y, yaw) in zip(ix.obj_qpos, np.asarray(objects, dtype=float), strict=True):
                q = ix.qpos0 + adr
                s[q: q + 2] = x, y
                s[q + 3: q + 7] = math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)
        if gripper is not None:
            g = np.asarray(gripper, dtype=float)
            s[ix.qpos0 + ix.grip_qpos[: len(g)]] = g
        return s

    # --- accessors on state arrays --------------------------------------------------------
    def object_positions(self, states: np.ndarray) -> np.ndarray:
        """(..., D, 3) object centre positions [x, y, z] (m)."""
        q = self.index.qpos0 + self.index.obj_qpos
        cols = q[:, None] + np.arange(3)[None, :]
        return states[..., cols]

    def object_poses(self, states: np.ndarray) -> np.ndarray:
        """(..., D, 3) planar object poses [x, y, yaw] (m, rad)."""
        q = self.index.qpos0 + self.index.obj_qpos
        xy = states[..., q[:, None] + np.arange(2)[None, :]]
        quat = states[..., q[:, None] + 3 + np.arange(4)[None, :]]
        return np.concatenate([xy, quat_yaw(quat)[..., None]], axis=-1)

    def object_speeds(self, states: np.ndarray) -> np.ndarray:
        """(..., D) linear speed of each object (m/s)."""
        d = self.index.qvel0 + self.index.obj_dof
        v = states[..., d[:, None] + np.arange(3)[None, :]]
        return np.linalg.norm(v, axis=-1)

    def gripper_pose(self, states: np.ndarray) -> np.ndarray:
        """(..., 4) gripper [x, y, yaw, finger opening] (m, m, rad, m)."""
        return states[..., self.index.qpos0 + self.index.grip_qpos]

    # --- accessors on the world's own data -----------------------------------------------
    def object_pose_now(self, name: str) -> np.ndarray:
        """[x, y, yaw] of the named object in the current data."""
        return self.object_poses(self.get_state())[self.object_names.index(name)]

    def gripper_pose_now(self) -> np.ndarray:
        """[x, y, yaw, finger] of the gripper in the current data."""
        return self.gripper_pose(self.get_state())
