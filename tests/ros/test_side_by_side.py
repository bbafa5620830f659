"""Two test runs side by side on one machine: each has its own loopback address for the
protocol fakes (tests/ros/fakes/_net.py) and its own ROS domain ids (tests/ros/rostools.py), and
neither takes the domain of a bringup running beside them."""

from __future__ import annotations

import ipaddress
import os
import socket
import tempfile
from pathlib import Path

import pytest
from fakes._net import HOST, TCP_PORTS, candidate_hosts, pick_host

from rostools import QUIET_S, DomainAllocator, bringup_domain, ros_domain, ros_env
from tamp_bringup.bringup import DOMAIN_IDS, DomainLock

ROOT = Path(__file__).resolve().parents[2]


def test_candidate_addresses_are_loopback_distinct_by_pid_and_never_127_0() -> None:
    firsts = [candidate_hosts(pid)[0] for pid in range(1, 3_750_000, 997)]
    assert len(set(firsts)) == len(firsts)
    for host in firsts[:500] + candidate_hosts(os.getpid()):
        address = ipaddress.ip_address(host)
        assert address.is_loopback and not host.startswith("127.0.")
        assert not host.endswith((".0", ".255"))


@pytest.mark.skipif(bool(os.environ.get("TAMP_FAKES_HOST")), reason="address given")
def test_a_second_run_gets_another_address_and_both_bind_the_fixed_ports() -> None:
    held: list = []
    other = pick_host(os.getpid(), held)  # a run whose first candidate is ours: the next one
    sockets = []
    try:
        assert other != HOST
        for host in (HOST, other):
            for port in TCP_PORTS:
                s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
                sockets.append(s)
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                s.bind((host, port))
                s.listen(1)
        client = socket.create_connection((other, TCP_PORTS[0]), timeout=2.0)
        client.close()
    finally:
        for s in sockets:
            s.close()
        for f in held:
            f.close()


def test_two_runs_and_a_bringup_never_share_a_domain(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # bringup's lock files there too
    run_a, run_b = DomainAllocator(str(tmp_path)), DomainAllocator(str(tmp_path))
    try:
        ids_a = {run_a.domain(name) for name in range(60, 70)}
        ids_b = {run_b.domain(name) for name in range(60, 70)}
        assert len(ids_a) == len(ids_b) == 10 and not ids_a & ids_b
        assert ids_a | ids_b <= set(DOMAIN_IDS)
        assert run_a.domain(60) == run_a.domain(60)  # one id per name within a test
        picked = DomainLock(None)  # a bringup picking a free domain: none of the tests'
        assert picked.domain not in ids_a | ids_b
        with pytest.raises(RuntimeError, match="in use"):  # bringup --domain: still held
            DomainLock(run_a.domain(61))
        handed = run_a.for_bringup(61)
        given = DomainLock(handed)  # now bringup --domain takes it ...
        assert handed not in {run_b.domain(name) for name in range(70, 80)}  # ... no other run
        given.release()
        picked.release()
        run_a.release()
        run_c = DomainAllocator(str(tmp_path))  # a later test: it passes over the ids just
        ids_c = {run_c.domain(name) for name in range(60, 70)}  # let go (QUIET_S)
        assert not ids_c & ids_a, QUIET_S
        run_c.release()
    finally:
        run_a.release()
        run_b.release()


def test_a_test_sees_one_id_per_name_everywhere() -> None:
    domain = ros_domain(60)
    assert ros_env(60)["ROS_DOMAIN_ID"] == str(domain) == bringup_domain(60)
    assert ros_domain(61) != domain
