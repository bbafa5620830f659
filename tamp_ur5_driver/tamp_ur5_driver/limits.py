"""The driver's own safety limits, applied to every command whoever sent it (no ROS here).

A planar command is (vx, vy, wz): the tool's velocity in the table frame (m/s, m/s,
rad/s). `Shaper.shape` turns the latest command into the one to send this controller
cycle: speed clamped to the maximum linear and angular speed (keeping the direction),
the velocity along x or y zeroed where it would take the tool out of the workspace box
before it could brake, then slewed to the maximum linear and angular acceleration. It
counts clamped commands (speed or workspace) and acceleration-limited cycles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tamp_planner.commands import clamp_planar

from .calibration import Limits

Twist = tuple[float, float, float]
ZERO: Twist = (0.0, 0.0, 0.0)


def clamp_speed(twist: Twist, limits: Limits) -> tuple[Twist, bool]:
    """Clamp a planar twist to max_linear_speed and max_angular_speed (see
    `clamp_planar`). Returns the twist and whether anything changed."""
    return clamp_planar(*twist, limits.max_linear_speed, limits.max_angular_speed)


def keep_in_workspace(twist: Twist, xy: tuple[float, float], limits: Limits, dt: float
                      ) -> tuple[Twist, bool]:
    """Zero vx or vy where the tool at xy (m, table frame) would leave the workspace box
    within one cycle dt (s) plus its braking distance at max_linear_acceleration. Moving
    back in from outside is allowed. Returns the twist and whether anything changed."""
    out = [twist[0], twist[1]]
    limited = False
    a = limits.max_linear_acceleration
    for axis, (lo, hi) in enumerate((limits.workspace[:2], limits.workspace[2:])):
        v = out[axis]
        reach = xy[axis] + v * dt + math.copysign(v * v / (2 * a), v)
        if (v > 0 and reach > hi) or (v < 0 and reach < lo):
            out[axis] = 0.0
            limited = True
    return (out[0], out[1], twist[2]), limited


def slew(target: Twist, previous: Twist, limits: Limits, dt: float) -> tuple[Twist, bool]:
    """Move from previous towards target by at most max_linear_acceleration * dt (as a
    planar vector) and max_angular_acceleration * dt. Returns it and whether it was cut."""
    dvx, dvy = target[0] - previous[0], target[1] - previous[1]
    dv, dv_max = math.hypot(dvx, dvy), limits.max_linear_acceleration * dt
    dw, dw_max = target[2] - previous[2], limits.max_angular_acceleration * dt
    cut = dv > dv_max * (1 + 1e-9) or abs(dw) > dw_max * (1 + 1e-9)
    if dv > dv_max:
        dvx, dvy = dvx * dv_max / dv, dvy * dv_max / dv
    dw = min(max(dw, -dw_max), dw_max)
    return (previous[0] + dvx, previous[1] + dvy, previous[2] + dw), cut


def clamp_finger(rate: float, limits: Limits) -> tuple[float, bool]:
    """Clip a finger velocity (m/s per finger) to +-max_finger_speed."""
    clipped = min(max(rate, -limits.max_finger_speed), limits.max_finger_speed)
    return clipped, clipped != rate


@dataclass
class Counters:
    """What the limits did, for the diagnostics."""

    clamped: int = 0  #: commands changed by the speed or workspace limits
    rejected: int = 0  #: commands ignored (not finite, wrong frame), taken as zero
    accel_limited: int = 0  #: controller cycles whose command was slewed


class Shaper:
    """Per-cycle command shaping with memory of the last command sent (for the slew)."""

    def __init__(self, limits: Limits, dt: float) -> None:
        self.limits, self.dt = limits, dt
        self.previous: Twist = ZERO
        self.counters = Counters()
        self._last_counted: object = None

    def reset(self) -> None:
        """The tool is at rest (after a stop): slew from zero again."""
        self.previous = ZERO

    def shape(self, command: Twist, xy: tuple[float, float], command_id: object = None
              ) -> Twist:
        """The twist to send this cycle for the latest command at tool position xy (m).

        command_id identifies the command message, so that a command held over several
        cycles is counted once as clamped."""
        limited, clamped = clamp_speed(command, self.limits)
        limited, boxed = keep_in_workspace(limited, xy, self.limits, self.dt)
        if (clamped or boxed) and (command_id is None or command_id != self._last_counted):
            self.counters.clamped += 1
            self._last_counted = command_id
        out, cut = slew(limited, self.previous, self.limits, self.dt)
        self.counters.accel_limited += cut
        self.previous = out
        return out
