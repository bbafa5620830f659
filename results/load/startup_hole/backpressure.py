"""Can a reader that stalls hold back a reliable writer? The planner's command stream
(/tamp/cmd_vel: reliable, volatile, keep last 50, Fast DDS publishing asynchronously, 50 Hz
from a thread) against a reader as the recorder subscribes (reliable, keep last 100, raw),
in three modes:
  none    the reader takes every message at once;
  block   its callback blocks 0.4 s every 0.5 s (a recorder's flush and fsync, which run on
          its executor, under disk writeback: up to 0.4 s measured, writeback.sh);
  stop    its whole process is SIGSTOPped for 0.4 s, 12 times, 0.5 s apart.
One line per mode: the publishes, the slowest one and the largest gap between two.

    python results/load/startup_hole/backpressure.py [SECONDS]
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

os.environ.setdefault("RMW_FASTRTPS_PUBLICATION_MODE", "ASYNCHRONOUS")
TOPIC = "/startup_hole/cmd"


def qos(depth: int):  # noqa: ANN201 - rclpy's QoSProfile
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      history=HistoryPolicy.KEEP_LAST, durability=DurabilityPolicy.VOLATILE)


def reader(block_s: float) -> None:
    """The reader process: spin until killed, blocking block_s every 0.5 s if asked."""
    import rclpy
    from geometry_msgs.msg import TwistStamped

    rclpy.init()
    node = rclpy.create_node("startup_hole_reader")
    last = [time.monotonic()]

    def on_message(_data: bytes) -> None:
        if block_s and time.monotonic() - last[0] > 0.5:
            time.sleep(block_s)
            last[0] = time.monotonic()

    node.create_subscription(TwistStamped, TOPIC, on_message, qos(100), raw=True)
    rclpy.spin(node)  # until SIGKILLed


def writer(seconds: float) -> tuple[int, float, float]:
    """Publish at 50 Hz for `seconds`: (publishes, slowest publish s, largest gap s)."""
    import rclpy
    from geometry_msgs.msg import TwistStamped

    rclpy.init()
    node = rclpy.create_node("startup_hole_writer")
    pub = node.create_publisher(TwistStamped, TOPIC, qos(50))
    while pub.get_subscription_count() == 0:
        time.sleep(0.01)
    slowest = gap = 0.0
    n, last = 0, time.monotonic()
    due, end = last, last + seconds
    while time.monotonic() < end:
        due += 0.02
        t0 = time.monotonic()
        pub.publish(TwistStamped())
        slowest, gap = max(slowest, time.monotonic() - t0), max(gap, t0 - last)
        n, last = n + 1, t0
        time.sleep(max(0.0, due - time.monotonic()))
    node.destroy_node()
    rclpy.shutdown()
    return n, slowest, gap


def stopper(pid: int, done: threading.Event) -> None:
    """SIGSTOP the reader for 0.4 s every 0.9 s, 12 times, from 2 s on."""
    time.sleep(2.0)
    for _ in range(12):
        if done.is_set():
            return
        os.kill(pid, signal.SIGSTOP)
        time.sleep(0.4)
        os.kill(pid, signal.SIGCONT)
        time.sleep(0.5)


def run_mode(mode: str, seconds: float) -> str:
    """One mode in a writer subprocess of its own, beside its reader."""
    block = "0.4" if mode == "block" else "0"
    read = subprocess.Popen([sys.executable, __file__, "--reader", block])
    done = threading.Event()
    if mode == "stop":
        threading.Thread(target=stopper, args=(read.pid, done), daemon=True).start()
    try:
        out = subprocess.run([sys.executable, __file__, "--writer", str(seconds)],
                             capture_output=True, text=True, timeout=seconds + 60)
    finally:
        done.set()
        read.kill()
        read.wait(timeout=10)
    return f"{mode}: {out.stdout.strip() or out.stderr.strip()}"


def main() -> None:
    """The three modes, one line each."""
    if sys.argv[1:2] == ["--reader"]:
        reader(float(sys.argv[2]))
    elif sys.argv[1:2] == ["--writer"]:
        n, slowest, gap = writer(float(sys.argv[2]))
        print(f"{n} publishes, slowest {1e3 * slowest:.1f} ms, largest gap {1e3 * gap:.1f} ms")
    else:
        seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 12.0
        for mode in ("none", "block", "stop"):
            print(run_mode(mode, seconds), flush=True)


if __name__ == "__main__":
    main()
