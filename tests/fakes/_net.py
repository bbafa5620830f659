"""Plumbing shared by the fakes: a loopback TCP listener that hands each client to a handler
thread, and can drop every client and refuse new ones for a while; `with` support."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable
from typing import Self

HOST = "127.0.0.1"  #: the fakes never listen anywhere else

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
