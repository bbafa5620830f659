"""Plumbing shared by the fakes: this test run's own loopback address, a TCP listener on it
that hands each client to a handler thread, and can drop every client and refuse new ones
for a while; `with` support.

The fakes listen on the real cell's fixed ports (RTDE 30004, ...), so two test runs on one
machine would collide on 127.0.0.1. Each run takes its own address instead: the whole of
127.0.0.0/8 is loopback on Linux. `HOST` is chosen once per process (the pytest run), from
its process id, as the first of a few candidates whose lock file this process can hold and
on which every fixed port of the fakes can be bound; `TAMP_FAKES_HOST` overrides it.
"""

from __future__ import annotations

import fcntl
import os
import socket
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Self

#: the fixed ports the fakes listen on: dashboard, secondary and script interfaces, RTDE,
#: Robotiq URCap (TCP); Motive's NatNet command port (UDP)
TCP_PORTS = (29999, 30002, 30003, 30004, 63352)
UDP_PORTS = (1510,)
_HOST_LOCK: list[IO[str]] = []  #: the lock file of this process's address, held to the end


def _can_bind(host: str) -> bool:
    """Whether every fixed port of the fakes is free on host."""
    for kind, ports in ((socket.SOCK_STREAM, TCP_PORTS), (socket.SOCK_DGRAM, UDP_PORTS)):
        for port in ports:
            with socket.socket(socket.AF_INET, kind) as s:
                if kind == socket.SOCK_STREAM:  # as Listener: TIME_WAIT of an old run is fine
                    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                try:
                    s.bind((host, port))
                except OSError:
                    return False
    return True


def candidate_hosts(pid: int, n: int = 16) -> list[str]:
    """n loopback addresses for process pid, 127.64.1.1 to 127.123.250.250: distinct pids
    below 3.75 million give distinct first candidates; never 127.0.x.x."""
    out = []
    for k in range(pid, pid + n):
        k %= 60 * 250 * 250
        out.append(f"127.{64 + k // 62500}.{1 + k // 250 % 250}.{1 + k % 250}")
    return out


def pick_host(pid: int | None = None, hold: list[IO[str]] = _HOST_LOCK) -> str:
    """The loopback address for the fakes of process pid (default: this one), its lock file
    appended to `hold` (see the module docstring)."""
    if os.environ.get("TAMP_FAKES_HOST"):
        return os.environ["TAMP_FAKES_HOST"]
    for host in candidate_hosts(os.getpid() if pid is None else pid):
        f = open(Path(tempfile.gettempdir()) / f"tamp-fakes-{host}.lock", "a")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        if _can_bind(host):
            hold.append(f)
            return host
        f.close()
    raise RuntimeError("no free loopback address for the fakes")


HOST = pick_host()  #: the fakes never listen anywhere else

Handler = Callable[[socket.socket], None]


class Closing:
    """`with fake:` returns the fake and calls its `close()` on the way out."""

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        raise NotImplementedError


def read_exact(sock: socket.socket, n: int) -> bytes:
    """Exactly n bytes from sock; raises ConnectionError on EOF."""
    out = bytearray()
    while len(out) < n:
        chunk = sock.recv(n - len(out))
        if not chunk:
            raise ConnectionError("peer closed")
        out += chunk
    return bytes(out)


def read_lines(sock: socket.socket) -> Iterator[bytes]:
    """The newline-terminated lines (without the newline) sock sends, until it closes."""
    buf = b""
    while True:
        chunk = sock.recv(4096)
        if not chunk:
            return
        buf += chunk
        while b"\n" in buf:
            line, buf = buf.split(b"\n", 1)
            yield line


class Listener:
    """Accepts TCP clients on HOST:port and runs `handler(sock)` in a thread per client."""

    def __init__(self, port: int, handler: Handler, name: str) -> None:
        self.port, self.handler, self.name = port, handler, name
        self._lock = threading.Lock()
        self._clients: set[socket.socket] = set()
        self._server: socket.socket | None = None
        self._closed = False
        self._open()

    def _open(self, timeout_s: float = 10.0) -> None:
        """Bind (retrying while an old socket of ours still holds the port) and listen."""
        deadline = time.monotonic() + timeout_s
        while True:
            srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                srv.bind((HOST, self.port))
                break
            except OSError:
                srv.close()
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)
        srv.listen(8)
        self._server = srv
        threading.Thread(target=self._accept, args=(srv,), name=f"{self.name}-accept",
                         daemon=True).start()

    def _accept(self, srv: socket.socket) -> None:
        while True:
            try:
                sock, _ = srv.accept()
            except OSError:
                return
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            with self._lock:
                if self._closed or srv is not self._server:
                    sock.close()
                    return
                self._clients.add(sock)
            threading.Thread(target=self._serve, args=(sock,), name=f"{self.name}-client",
                             daemon=True).start()

    def _serve(self, sock: socket.socket) -> None:
        try:
            self.handler(sock)
        except OSError:
            pass
        finally:
            with self._lock:
                self._clients.discard(sock)
            sock.close()

    def drop_clients(self) -> None:
        """Close every client connection (the peer sees a reset or EOF)."""
        with self._lock:
            clients, self._clients = list(self._clients), set()
        for sock in clients:
            _hard_close(sock)

    def pause(self) -> None:
        """Stop listening (new connections are refused) and drop every client."""
        with self._lock:
            srv, self._server = self._server, None
        if srv is not None:
            _hard_close(srv)  # shutdown() wakes the accept() blocked on it (Linux)
        self.drop_clients()

    def resume(self) -> None:
        """Listen again after pause()."""
        with self._lock:
            if self._server is not None or self._closed:
                return
        self._open()

    def close(self) -> None:
        """Stop for good."""
        with self._lock:
            self._closed = True
        self.pause()


def _hard_close(sock: socket.socket) -> None:
    try:
        sock.shutdown(socket.SHUT_RDWR)
    except OSError:
        pass
    sock.close()
