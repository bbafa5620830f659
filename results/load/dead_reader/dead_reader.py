"""Does a publish wait for a reader that stopped reading and was killed? (docs/ros.md,
"Reliability").

One publisher process sends a JointState every 2 ms for 50 s while a ticker thread beside
it wakes every 2 ms; a subscriber process is started 10 times, and each time SIGSTOPped
after 2.5 s (it stops reading, as a planner busy or frozen) and SIGKILLed 2 s later.
Prints every publish slower than 10 ms and every ticker gap over 50 ms (a publish that
holds the GIL stops the ticker too), then how many publishes took over 0.5 s and the
worst of each.

Usage, from the repository root, one run per publication mode (run.sh runs both):
  RMW_FASTRTPS_PUBLICATION_MODE=SYNCHRONOUS .venv/bin/python \
    results/load/dead_reader/dead_reader.py
(ROS_DOMAIN_ID 77 unless set; discovery on localhost.)
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

TOPIC, PERIOD_S, RUN_S, CYCLES = "/dead_reader_test", 0.002, 50.0, 10


def subscriber() -> None:
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node("dead_reader_sub")
    node.create_subscription(JointState, TOPIC, lambda _: None, qos_profile_sensor_data)
    rclpy.spin(node)


def readers(stop: threading.Event) -> None:
    env = dict(os.environ)
    for _ in range(CYCLES):
        sub = subprocess.Popen([sys.executable, __file__, "sub"], env=env)
        if stop.wait(2.5):
            sub.kill()
            return
        sub.send_signal(signal.SIGSTOP)
        stop.wait(2.0)
        sub.kill()
        sub.wait()


def main() -> None:
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node("dead_reader_pub")
    pub = node.create_publisher(JointState, TOPIC, qos_profile_sensor_data)
    t0, stop = time.monotonic(), threading.Event()
    worst = {"publish": 0.0, "ticker": 0.0}
    held = 0  # publishes that took over 0.5 s

    def ticker() -> None:
        last = time.monotonic()
        while not stop.is_set():
            time.sleep(PERIOD_S)
            now = time.monotonic()
            if now - last > 0.05:
                print(f"{now - t0:6.2f} s: ticker gap {1000 * (now - last):.0f} ms", flush=True)
            worst["ticker"] = max(worst["ticker"], now - last)
            last = now

    threads = [threading.Thread(target=ticker), threading.Thread(target=readers, args=(stop,))]
    for t in threads:
        t.start()
    msg = JointState(name=["a", "b"], position=[1.0, 2.0], velocity=[0.0, 0.0])
    while time.monotonic() - t0 < RUN_S:
        a = time.monotonic()
        pub.publish(msg)
        took = time.monotonic() - a
        if took > 0.01:
            print(f"{a - t0:6.2f} s: publish took {1000 * took:.0f} ms", flush=True)
        worst["publish"] = max(worst["publish"], took)
        held += took > 0.5
        time.sleep(PERIOD_S)
    stop.set()
    for t in threads:
        t.join()
    mode = os.environ.get("RMW_FASTRTPS_PUBLICATION_MODE", "SYNCHRONOUS (unset)")
    print(f"{mode}: {held} publishes over 0.5 s, slowest {1000 * worst['publish']:.0f} ms, "
          f"longest ticker gap {1000 * worst['ticker']:.0f} ms", flush=True)


if __name__ == "__main__":
    os.environ.setdefault("ROS_DOMAIN_ID", "77")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    subscriber() if sys.argv[1:] == ["sub"] else main()
