"""Task-adaptive pushing planner (TAMPC, UAMPC, MPC) on MuJoCo.

MuJoCo picks its OpenGL backend when it is first imported; offscreen EGL is the default
here (snapshots on headless machines) unless MUJOCO_GL says otherwise.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
