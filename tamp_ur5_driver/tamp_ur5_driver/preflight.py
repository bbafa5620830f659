"""The preflight check of the real cell (`bringup --robot ur5 --check`), without ROS: connect
to everything a run needs and move nothing.

Each probe gives `Check`s, one line each: ok, or failed with the reason and what to do.
- calibration: the file loads and every field is valid (and mocap.bodies keeps the scene's
  objects); a bad field fails this check only, the probes go on with the sections that
  are valid (the defaults for a bad one);
- UR controller: the dashboard server's read-only queries and an RTDE receive interface:
  robot mode RUNNING, safety mode NORMAL or REDUCED, no protective stop;
- control program: ur_rtde's control script uploaded (the driver's own start: the script
  then waits for commands), running by RTDE and by the dashboard, then stopped again. Not
  tried while the controller is not ready or another program runs;
- RTDE rate: 1 / the median gap of the controller's timestamps over the window (robust to
  samples the poll missed), against robot.control_rate_hz;
- gripper: GET only (STA, POS, FLT) on the URCap socket: a gripper that is not activated is
  reported, never activated (activation strokes the fingers);
- motion capture: NatNet connect, Motive's frame rate (its frame numbers over its
  timestamps) and the rate of the frames that arrive;
- rigid body NAME (each scene object, and each body mocap.bodies names): among Motive's
  rigid bodies, tracked (the tracking-valid flag), at the frame rate, Motive's latency.

Nothing here sends a motion command: no speedL, no speedStop, no watchdog, no gripper SET,
no dashboard command but the read-only queries (arm_worker.DASHBOARD_QUERIES). The probes
run side by side (`cell_checks`), ur_rtde in the arm worker process as in the driver.
"""

from __future__ import annotations

import statistics
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

from natnet import DataDescriptions, DataFrame, NatNetError

from tamp_planner.yamlfile import YamlFileError, read_yaml

from .arm import (
    CALL_TIMEOUT_S,
    CONNECT_TIMEOUT_S,
    PROTECTIVE_STOP_BIT,
    ROBOT_RUNNING,
    SAFETY_NAMES,
    SAFETY_OK,
    ArmLost,
    WorkerLink,
)
from .calibration import (
    CalibrationError,
    GripperCalibration,
    MocapCalibration,
    RobotCalibration,
    load_calibration,
    optional_section,
)
from .mocap import CONNECT_TIMEOUT_S as MOCAP_CONNECT_S
from .mocap import MODELDEF_RETRY_S, TickRate, motive_latency, natnet_client
from .robotiq import RobotiqClient, RobotiqError, opening

RATE_TOLERANCE = 0.9  #: a stream below this share of its expected rate fails
MIN_MOCAP_HZ = 100.0  #: Motive slower than this fails (the stack is run at 120 Hz)
MAX_MOCAP_LATENCY_S = 0.05  #: Motive's median latency above this fails (stale at 0.2 s)
FIRST_FRAME_S = 2.0  #: Motive answered: its first frame must come within this (s)
ROBOT_MODES = {-1: "NO_CONTROLLER", 0: "DISCONNECTED", 1: "CONFIRM_SAFETY", 2: "BOOTING",
               3: "POWER_OFF", 4: "POWER_ON", 5: "IDLE", 6: "BACKDRIVE", 7: "RUNNING",
               8: "UPDATING_FIRMWARE"}
RUNTIME_STATES = {0: "STOPPING", 1: "STOPPED", 2: "PLAYING", 3: "PAUSING", 4: "PAUSED",
                  5: "RESUMING"}
EXAMPLE = "tamp_ur5_driver/config/calibration.example.yaml"


@dataclass
class Check:
    """One line of the preflight: ok, or failed with the reason (detail) and what to do."""

    name: str
    ok: bool
    detail: str  #: what was found, or why it failed
    fix: str = ""  #: what to do about a failure
    values: dict[str, object] = field(default_factory=dict)  #: measured values (--json)


def passed(name: str, detail: str, **values: object) -> Check:
    """An ok check."""
    return Check(name, True, detail, "", values)


def failed(name: str, reason: str, fix: str, **values: object) -> Check:
    """A failed check: why, and what to do."""
    return Check(name, False, reason, fix, values)


def median_rate(stamps: Sequence[float]) -> float | None:
    """Hz: 1 / the median gap between consecutive increasing stamps (s); None below two."""
    gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False) if b > a]
    return 1.0 / statistics.median(gaps) if gaps else None


def guarded(name: str, probe: Callable[[], list[Check]]) -> list[Check]:
    """probe(), or one failed check if the probe itself raised."""
    try:
        return probe()
    except Exception as exc:  # a bug or a surprise of a library: reported, not a traceback
        return [failed(name, f"the check itself failed: {type(exc).__name__}: {exc}",
                       "report this with the output above")]


# --- the calibration ----------------------------------------------------------------------
@dataclass(frozen=True)
class Settings:
    """What the probes need of the calibration."""

    robot: RobotCalibration = RobotCalibration()
    gripper: GripperCalibration = GripperCalibration()
    mocap: MocapCalibration = MocapCalibration()


def _salvage(path: str) -> Settings:
    """The valid sections of a calibration that does not load as a whole (defaults for the
    others)."""
    try:
        raw = read_yaml(path)
    except (YamlFileError, OSError):
        return Settings()
    got = {}
    for name in ("robot", "gripper", "mocap"):
        try:
            got[name] = optional_section(raw, name)
        except CalibrationError:
            pass
    return Settings(**got)


def calibration_check(path: str, scene_bodies: Sequence[str]) -> tuple[Check, Settings]:
    """The calibration file loads, every field valid, and mocap.bodies (if it restricts the
    bodies) keeps the scene's objects; with the settings for the probes."""
    name = "calibration"
    try:
        cal = load_calibration(path)
    except CalibrationError as exc:
        return failed(name, f"{path}: {exc}", f"fix it ({EXAMPLE} lists every field with "
                      "its unit); the other checks used its valid sections"), _salvage(path)
    except OSError as exc:
        return failed(name, f"cannot read {path}: {exc.strerror or exc}",
                      "give --calibration the cell's calibration file"), Settings()
    settings = Settings(cal.robot, cal.gripper, cal.mocap)
    left_out = [b for b in scene_bodies if cal.mocap.bodies and b not in cal.mocap.bodies]
    if left_out:
        return failed(name, f"mocap.bodies {list(cal.mocap.bodies)} leaves out the scene's "
                      f"{', '.join(left_out)}: the driver would not publish it",
                      "add it to mocap.bodies, or leave mocap.bodies empty (every body)"
                      ), settings
    return passed(name, f"{path}: every field valid (robot {cal.robot.control_rate_hz:g} Hz, "
                  f"gripper {'port ' + str(cal.gripper.port) if cal.gripper.enabled else 'off'}"
                  f", Motive command port {cal.mocap.command_port})"), settings


def needed_bodies(scene_bodies: Sequence[str], mocap: MocapCalibration) -> list[str]:
    """The rigid bodies a run needs: the scene's objects, and those mocap.bodies names."""
    return list(dict.fromkeys([*scene_bodies, *mocap.bodies]))


# --- the arm: controller, control program, RTDE rate ---------------------------------------
Reply = tuple[bool, Any]  #: (True, a worker's reply) or (False, why not)


def _ask(link: WorkerLink, request: tuple, timeout_s: float = CALL_TIMEOUT_S) -> Reply:
    """(True, the reply) or (False, why) of one worker request."""
    try:
        status, payload = link.call(request, timeout_s)
    except ArmLost as exc:
        return False, str(exc)
    return (status == "ok"), payload


def _mode_name(table: dict[int, str], value: int) -> str:
    return f"{table.get(value, 'UNKNOWN')} ({value})"


def controller_check(host: str, dash: Reply, rtde: Reply) -> Check:
    """Robot mode, safety mode and protective stop, from RTDE (and the dashboard's words)."""
    name = "UR controller"
    if not rtde[0]:
        where = "" if dash[0] else f"; dashboard (29999): {dash[1]}"
        return failed(name, f"no RTDE (port 30004) from {host}: {rtde[1]}{where}",
                      "check that the controller is on and reachable (--robot-ip, the LAN "
                      "cable), and that no fieldbus holds the RTDE registers")
    state = rtde[1]
    said = dash[1] if dash[0] else {}
    words = ", ".join(str(said[k]) for k in ("robotmode", "safetymode") if k in said)
    values = {"robot_mode": state["robot_mode"], "safety_mode": state["safety_mode"],
              "safety_status_bits": state["safety_status_bits"],
              "polyscope": said.get("polyscopeVersion")}
    safety, protective = state["safety_mode"], bool(state["safety_status_bits"]
                                                    & PROTECTIVE_STOP_BIT)
    if protective or safety not in SAFETY_OK:
        return failed(name, f"safety mode {_mode_name(SAFETY_NAMES, safety)}"
                      + (", protective stop" if protective else "") + f" (dashboard: {words})",
                      "find what stopped the arm and clear it, then unlock the stop on the "
                      "pendant (a protective stop: Unlock; an emergency stop: release it, "
                      "reset and start the arm)", **values)
    if state["robot_mode"] != ROBOT_RUNNING:
        return failed(name, f"robot mode {_mode_name(ROBOT_MODES, state['robot_mode'])}, not "
                      f"RUNNING (dashboard: {words})", "on the pendant: power the arm on and "
                      "release the brakes (Initialize: ON, then START)", **values)
    if not dash[0]:
        return failed(name, f"RTDE answers, the dashboard server (29999) does not: {dash[1]}",
                      "restart the controller's dashboard server (reboot the controller)",
                      **values)
    return passed(name, f"PolyScope {said.get('polyscopeVersion')}; robot mode RUNNING, safety "
                  f"mode {SAFETY_OK[safety]} (dashboard: {words})", **values)


def _program_words(dash: Reply) -> str:
    said = dash[1] if dash[0] else {}
    if not said:
        return f"dashboard: {dash[1]}"
    return (f"dashboard: program running {str(said.get('running')).lower()}, "
            f"{said.get('programState')}")


def program_check(link: WorkerLink, host: str, dash: Reply, controller: Check) -> Check:
    """ur_rtde's control script starts and runs (by RTDE and the dashboard), then stopped."""
    name = "control program"
    if not controller.ok:
        return failed(name, "not tried while the UR controller check fails",
                      "clear the UR controller's problem first")
    if dash[0] and dash[1].get("running"):
        return failed(name, f"another program runs ({_program_words(dash)}); the driver would "
                      "stop it to upload ur_rtde's control script",
                      "stop that program on the pendant")
    ok, state = _ask(link, ("control",), CONNECT_TIMEOUT_S)
    during = _ask(link, ("dashboard", host, ["running", "programState"]))
    if not ok:
        return failed(name, f"ur_rtde's control script did not start: {state} "
                      f"({_program_words(during)})", "on the pendant: close any popup, switch "
                      "an e-Series to Remote Control, and free the RTDE input registers 0-23 "
                      "of any fieldbus (EtherNet/IP, PROFINET, MODBUS)")
    runtime = state["runtime_state"]
    stopped, _ = _ask(link, ("stop_script",))  # and no speedStop: nothing moved
    running = bool(during[0] and during[1].get("running"))
    values = {"runtime_state": runtime, "dashboard_running": running, "stopped_again": stopped}
    if runtime != 2 or not running:
        return failed(name, f"ur_rtde's control script was uploaded but does not run: runtime "
                      f"state {_mode_name(RUNTIME_STATES, runtime)} ({_program_words(during)})",
                      "look at the pendant's log for why the program stopped", **values)
    if not stopped:
        return failed(name, "ur_rtde's control script starts and runs, but did not stop again",
                      "stop the program on the pendant", **values)
    return passed(name, f"ur_rtde's control script starts and runs (runtime state PLAYING; "
                  f"{_program_words(during)}), stopped again", **values)


def rtde_rate_check(sample: Reply | None, expected_hz: float, seconds: float) -> Check:
    """The RTDE data rate (median gap of the controller's timestamps) against expected."""
    name = "RTDE rate"
    if sample is None or not sample[0]:
        return failed(name, "not measured: no RTDE connection" + (
            f" ({sample[1]})" if sample else " (see UR controller)"),
            "clear the UR controller's problem first")
    stamps = sample[1]
    hz = median_rate(stamps)
    values = {"rate_hz": None if hz is None else round(hz, 2), "expected_hz": expected_hz,
              "samples": len(stamps), "window_s": seconds}
    if hz is None or hz < RATE_TOLERANCE * expected_hz:
        got = "no data" if hz is None else f"{hz:.1f} Hz"
        return failed(name, f"{got} over {seconds:g} s ({len(stamps)} samples), expected "
                      f"{expected_hz:g} Hz (robot.control_rate_hz)",
                      "set robot.control_rate_hz to the controller's rate (CB3 125, e-Series "
                      "500); if it is right, use a wired LAN to the controller and no other "
                      "RTDE client", **values)
    return passed(name, f"{hz:.1f} Hz over {seconds:g} s ({len(stamps)} samples), expected "
                  f"{expected_hz:g} Hz", **values)


def arm_checks(host: str, robot: RobotCalibration, seconds: float) -> list[Check]:
    """UR controller, control program and RTDE rate, through one arm worker process."""
    link = WorkerLink()
    try:
        dash = _ask(link, ("dashboard", host, ["polyscopeVersion", "robotmode", "safetymode",
                                               "running", "programState"]), CONNECT_TIMEOUT_S)
        rtde = _ask(link, ("receive", host, robot.control_rate_hz), CONNECT_TIMEOUT_S)
        sample = _ask(link, ("sample", seconds), seconds + CONNECT_TIMEOUT_S) if rtde[0] else None
        controller = controller_check(host, dash, rtde)
        program = program_check(link, host, dash, controller)
        return [controller, program, rtde_rate_check(sample, robot.control_rate_hz, seconds)]
    finally:
        link.kill()


# --- the gripper --------------------------------------------------------------------------
def gripper_check(host: str, g: GripperCalibration) -> Check:
    """Activation, position and fault of the Robotiq gripper, by GET only."""
    name = "gripper"
    if not g.enabled:
        return passed(name, "disabled in the calibration (gripper.enabled: false)")
    try:
        client = RobotiqClient(host, g.port)
        try:
            sta, pos, flt = (client.get(r) for r in ("STA", "POS", "FLT"))
        finally:
            client.close()
    except RobotiqError as exc:
        return failed(name, f"no Robotiq URCap socket: {exc}", "install and enable the "
                      "Robotiq Grippers URCap on the controller, or set gripper.port")
    values = {"STA": sta, "POS": pos, "FLT": flt, "opening_m": round(opening(pos, g), 4)}
    where = f"position {pos} ({1000 * opening(pos, g):.1f} mm open per finger)"
    if flt:
        return failed(name, f"fault FLT {flt}, {where}", "see the fault on the pendant "
                      "(Robotiq URCap), clear it (reset, then activate)", **values)
    if sta != 3:
        return failed(name, f"not activated (STA {sta}), {where}", "activate it on the "
                      "pendant (Robotiq Grippers URCap: Activate) with the fingers' way clear: "
                      "activation opens and closes them fully (the check never activates it)",
                      **values)
    return passed(name, f"activated (STA 3), {where}, no fault", **values)


# --- motion capture -----------------------------------------------------------------------
class FrameLog:
    """What the NatNet client delivered: model names, frames, each body's tracked frames and
    Motive's latency (NatNet's threads write, the probe reads)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.names: dict[int, str] = {}
        self.described = False  #: Motive's model definitions came
        self.frames: list[tuple[int, float]] = []  #: (frame number, Motive timestamp s)
        self.seen: dict[int, int] = {}  #: body id -> frames that carry it
        self.tracked: dict[int, list[float]] = {}  #: body id -> timestamps it was tracked at
        self.latency: list[float] = []  #: s, per frame where NatNet gives it
        self._ticks = TickRate()

    def on_descriptions(self, desc: DataDescriptions) -> None:
        """Motive's model definitions: rigid body names by id."""
        with self.lock:
            self.names = {rb.id_num: rb.name for rb in desc.rigid_bodies}
            self.described = True

    def on_frame(self, frame: DataFrame) -> None:
        """One frame: its number, timestamp, latency and bodies."""
        s = frame.suffix
        with self.lock:
            self.frames.append((frame.prefix.frame_number, s.timestamp))
            latency = motive_latency(s, self._ticks)
            if latency is not None:
                self.latency.append(latency)
            for body in frame.rigid_bodies or ():
                self.seen[body.id_num] = self.seen.get(body.id_num, 0) + 1
                if body.tracking_valid is not False:
                    self.tracked.setdefault(body.id_num, []).append(s.timestamp)

    def collect(self, client, seconds: float) -> None:
        """Ask for the model definitions until they come; return `seconds` after the first
        frame, or FIRST_FRAME_S after the start without one."""
        start, asked, first = time.monotonic(), -float("inf"), None
        while True:
            now = time.monotonic()
            with self.lock:
                have_names, have_frame = self.described, bool(self.frames)
            if have_frame and first is None:
                first = now
            if first is None and now - start > FIRST_FRAME_S:
                return
            if first is not None and now - first >= seconds:
                return
            if not have_names and now - asked > MODELDEF_RETRY_S:
                client.request_modeldef()
                asked = now
            time.sleep(0.02)


def motive_rate(frames: Sequence[tuple[int, float]]) -> float | None:
    """Motive's own frame rate (Hz): frame numbers over timestamps, median of the gaps."""
    rates = [(n2 - n1) / (t2 - t1) for (n1, t1), (n2, t2) in zip(frames, frames[1:],
                                                                    strict=False)
             if n2 > n1 and t2 > t1]
    return statistics.median(rates) if rates else None


def stream_check(log: FrameLog, server: str, info, seconds: float) -> Check:
    """Motive answers, streams frames fast enough, and they all arrive."""
    name = "motion capture"
    who = f"{info.application_name} {info.server_version} (NatNet " \
          f"{info.nat_net_protocol_version}) at {server}"
    with log.lock:
        frames, names = list(log.frames), sorted(log.names.values())
    if not frames:
        return failed(name, f"{who} answered but sent no frame in {FIRST_FRAME_S:g} s",
                      "in Motive: live mode (not paused), Data Streaming on, rigid bodies "
                      "streamed")
    motive, arrived = motive_rate(frames), median_rate([t for _, t in frames])
    values = {"motive_hz": motive and round(motive, 1), "arrived_hz": arrived and round(
        arrived, 1), "frames": len(frames), "rigid_bodies": names, "window_s": seconds}
    rates = f"{arrived or 0:.0f} Hz of Motive's {motive or 0:.0f} Hz arrive"
    if motive is None or arrived is None:
        return failed(name, f"{who}: too few frames to measure ({len(frames)})",
                      "check again with a longer --check-seconds", **values)
    if motive < MIN_MOCAP_HZ:
        return failed(name, f"{who} runs at {motive:.0f} Hz; the stack expects {MIN_MOCAP_HZ:g}"
                      " Hz or more (120 Hz nominal)", "raise Motive's camera frame rate to "
                      "120 Hz", **values)
    if arrived < RATE_TOLERANCE * motive:
        return failed(name, f"{who}: {rates}: frames are lost on the way", "connect Motive's "
                      "PC by a wired LAN (no Wi-Fi), Transmission Type Unicast", **values)
    return passed(name, f"{who}: {rates}; rigid bodies {', '.join(names) or 'none'}",
                  **values)


def body_check(log: FrameLog, body: str) -> Check:
    """One rigid body the run needs: in Motive's model, tracked, at Motive's rate, Motive's
    latency."""
    name = f"rigid body '{body}'"
    with log.lock:
        ids = [i for i, n in log.names.items() if n == body]
        names, frames, described = sorted(log.names.values()), len(log.frames), log.described
        motive = motive_rate(log.frames)
        seen = log.seen.get(ids[0], 0) if ids else 0
        stamps = list(log.tracked.get(ids[0], [])) if ids else []
        latency = statistics.median(log.latency) if log.latency else None
    if not frames:
        return failed(name, "not checked: no frames (see motion capture)",
                      "clear the motion capture's problem first")
    if not described:
        return failed(name, "Motive sent no model definitions (rigid body names)",
                      "in Motive's Data Streaming pane, stream rigid bodies")
    if not ids:
        return failed(name, f"not among Motive's rigid bodies ({', '.join(names) or 'none'})",
                      f"in Motive, make a rigid body named '{body}' (as the scene names it), "
                      "its pivot at the object's centre, and stream it")
    hz = median_rate(stamps)
    values = {"frames": frames, "carried": seen, "tracked": len(stamps),
              "rate_hz": hz and round(hz, 1),
              "latency_s": None if latency is None else round(latency, 4)}
    counts = f"tracked in {len(stamps)} of {frames} frames"
    if not stamps:
        return failed(name, f"not tracked: {counts} (tracking-valid flag off)", "make its "
                      "markers visible to the cameras: inside the capture volume, uncovered",
                      **values)
    lat = "Motive's latency not given" if latency is None else \
        f"Motive's latency {1000 * latency:.1f} ms"
    if len(stamps) < RATE_TOLERANCE * frames:
        return failed(name, f"{counts} ({hz or 0:.0f} Hz): tracking drops out", "make its "
                      "markers visible to every camera; check for reflections", **values)
    if hz is None or motive is None or hz < RATE_TOLERANCE * motive:
        return failed(name, f"{counts}, but at {hz or 0:.0f} Hz of Motive's {motive or 0:.0f} Hz",
                      "see motion capture: its frames are lost on the way", **values)
    if latency is not None and latency > MAX_MOCAP_LATENCY_S:
        return failed(name, f"{counts}, but {lat} (above {1000 * MAX_MOCAP_LATENCY_S:.0f} ms)",
                      "lighten Motive's load (fewer assets, no recording while streaming)",
                      **values)
    return passed(name, f"{counts} ({hz or 0:.0f} Hz), {lat}", **values)


def mocap_checks(server: str, mocap: MocapCalibration, bodies: Sequence[str],
                 seconds: float) -> list[Check]:
    """The motion-capture stream and each rigid body the run needs, over one NatNet client."""
    log = FrameLog()
    client = natnet_client(server, mocap)
    client.on_data_description_received_event.handlers.append(log.on_descriptions)
    client.on_data_frame_received_event.handlers.append(log.on_frame)
    problem = None
    try:
        client.connect(timeout=MOCAP_CONNECT_S)
        info = client.server_info
        client.run_async()
        log.collect(client, seconds)
    except (TimeoutError, OSError, NatNetError) as exc:
        problem = f"no answer from Motive at {server}:{mocap.command_port} " \
                  f"({type(exc).__name__}{': ' + str(exc) if str(exc) else ''})"
    except (TypeError, ValueError, IndexError) as exc:  # a frame before the server info
        problem = f"a packet before Motive's server info ({type(exc).__name__}: {exc})"
    finally:
        client.shutdown()
    if problem is not None:
        return [failed("motion capture", problem, "in Motive: Data Streaming on, Transmission "
                       "Type Unicast, local interface the LAN address; check --mocap-server "
                       "and mocap.command_port"),
                *(failed(f"rigid body '{b}'", "not checked: no motion capture",
                         "clear the motion capture's problem first") for b in bodies)]
    stream = stream_check(log, server, info, seconds)
    return [stream, *(body_check(log, b) for b in bodies)]


# --- all of them --------------------------------------------------------------------------
def cell_checks(robot_ip: str, mocap_server: str, calibration_file: str,
                scene_bodies: Sequence[str], seconds: float) -> list[Check]:
    """Calibration, then the arm, gripper and motion-capture probes side by side (each
    measures for `seconds`)."""
    cal, settings = calibration_check(calibration_file, scene_bodies)
    bodies = needed_bodies(scene_bodies, settings.mocap)
    with ThreadPoolExecutor(3) as pool:
        arm = pool.submit(guarded, "UR controller",
                          lambda: arm_checks(robot_ip, settings.robot, seconds))
        grip = pool.submit(guarded, "gripper",
                           lambda: [gripper_check(robot_ip, settings.gripper)])
        mocap = pool.submit(guarded, "motion capture",
                            lambda: mocap_checks(mocap_server, settings.mocap, bodies, seconds))
        return [cal, *arm.result(), *grip.result(), *mocap.result()]
