"""``qsn3d serve --workers N``: uvicorn's worker supervisor, each worker listening on a socket of its own.

uvicorn's supervisor binds one socket and hands it to every worker; a worker woken by a burst of new
connections accepts them all at once (an event loop accepts until the queue is empty), and keep-alive
connections stay with the worker that accepted them. Sixteen clients connecting at once then often end up
on one worker of two, which does the work of both (measured: 2 workers at 1.0-1.15 cores and no faster
than one in two rounds of three). Here each worker gets its own socket bound to the same address with
``SO_REUSEPORT``, and the kernel spreads new connections over the workers' sockets by their addresses.

The supervisor is uvicorn's own (health checks, a dead worker replaced, SIGHUP/TTIN/TTOU); only the
sockets differ. The parent closes its copy of a socket once the worker holding it has started, so that a
worker that dies takes its socket with it and the kernel sends no more connections there.
"""

from __future__ import annotations

import socket
from typing import Any

from uvicorn.config import Config
from uvicorn.supervisors import Multiprocess


def reuse_port_socket(host: str, port: int, backlog: int) -> socket.socket:
    """A listening TCP socket on ``host``:``port`` that other ``SO_REUSEPORT`` sockets may share."""
    family, kind, proto, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
    sock = socket.socket(family, kind, proto)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        sock.bind(address)
        sock.listen(backlog)
        sock.set_inheritable(True)
    except OSError:
        sock.close()
        raise
    return sock


def address_is_free(host: str, port: int) -> None:
    """OSError (address in use) when anything listens on ``host``:``port``, SO_REUSEPORT or not: a second
    service started on the port must fail, not share the first one's connections."""
    family, kind, proto, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
    with socket.socket(family, kind, proto) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        probe.bind(address)


class ReusePortWorkers(Multiprocess):
    """uvicorn's :class:`Multiprocess` giving each worker it starts a new ``SO_REUSEPORT`` socket."""

    def __init__(self, config: Config) -> None:
        self._handed: list[socket.socket] = []
        address_is_free(config.host, config.port)
        super().__init__(config, sockets=[])

    @property
    def sockets(self) -> list[socket.socket]:  # read each time the supervisor makes a worker
        sock = reuse_port_socket(self.config.host, self.config.port, self.config.backlog)
        self._handed.append(sock)
        return [sock]

    @sockets.setter
    def sockets(self, value: list[socket.socket]) -> None:  # uvicorn's __init__ sets it: not used here
        pass

    def _close_handed(self) -> None:
        # Started workers hold their own copies (the spawn start duplicated the descriptors).
        while self._handed:
            self._handed.pop().close()

    def init_processes(self) -> None:
        super().init_processes()
        self._close_handed()

    def restart_all(self) -> None:
        super().restart_all()
        self._close_handed()

    def keep_subprocess_alive(self) -> None:
        super().keep_subprocess_alive()
        self._close_handed()

    def handle_ttin(self) -> None:
        super().handle_ttin()
        self._close_handed()


def run_workers(app: str, **options: Any) -> None:
    """``uvicorn.run(app, workers=N, ...)`` with :class:`ReusePortWorkers` as the supervisor."""
    config = Config(app, **options)
    ReusePortWorkers(config).run()
