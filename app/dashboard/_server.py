"""Start the viser server, one :class:`Session` per browser tab."""

from __future__ import annotations

import contextlib
import errno
import io
import socket
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

import viser

from .._atlas_source import AtlasSource, bundled_source, open_source
from ._session import Session
from ._warmup import WARMUP

EXIT_PORT_BUSY = 2
"""Exit status of ``serve`` when the requested port is taken."""


class PortBusyError(OSError):
    """The requested port is in use (viser would silently take the next one)."""


def _check_port(host: str, port: int) -> None:
    """Raise :class:`PortBusyError` if ``port`` cannot be bound on ``host``."""
    if port == 0:
        return
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((host, port))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise PortBusyError(errno.EADDRINUSE, f"port {port} on {host} is already in use") from None
            raise


class Dashboard:
    """A running dashboard server (start with :func:`start`).

    Attributes:
        server: The viser server.
        sessions: Live sessions by client id.
    """

    def __init__(self, server: viser.ViserServer, host: str, *, atlas: Sequence[AtlasSource] = ()) -> None:
        self.server = server
        self.host = host
        self.atlas = tuple(atlas)
        """The datasets of every tab's Atlas tab besides the bundled one (read once, shared)."""
        self.sessions: dict[int, Session] = {}
        self._lock = threading.Lock()
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)

    @property
    def port(self) -> int:
        """The port actually bound."""
        return self.server.get_port()

    @property
    def url(self) -> str:
        """The address to open in a browser."""
        host = "localhost" if self.host in ("0.0.0.0", "::") else self.host
        return f"http://[{host}]:{self.port}/" if ":" in host else f"http://{host}:{self.port}/"  # IPv6 in brackets

    def _connect(self, client: viser.ClientHandle) -> None:
        session = Session(client, atlas=[bundled_source(), *self.atlas])
        with self._lock:
            self.sessions[client.client_id] = session

    def _disconnect(self, client: viser.ClientHandle) -> None:
        # close before forgetting it: a session that is no longer listed has stopped its work
        with self._lock:
            session = self.sessions.get(client.client_id)
        if session is not None:
            session.close()
        with self._lock:
            self.sessions.pop(client.client_id, None)

    def stop(self) -> None:
        """Stop every session and the server."""
        with self._lock:
            sessions = list(self.sessions.values())
            self.sessions.clear()
        for s in sessions:
            s.close()
        with contextlib.redirect_stdout(io.StringIO()):
            self.server.stop()


def start(*, host: str = "127.0.0.1", port: int = 8080, atlas: str | Path | Sequence[AtlasSource] | None = None) -> Dashboard:
    """Start the dashboard in this process and return at once (the server runs in threads).

    Args:
        host: Interface to bind (``0.0.0.0`` shares it on the network).
        port: TCP port; ``0`` picks a free one (read it from :attr:`Dashboard.port`).
        atlas: An atlas dataset directory for the Atlas tab (read and checked before the server starts),
            or datasets already read.

    Raises:
        PortBusyError: If ``port`` is taken.
        RedundancyError: If ``atlas`` cannot be read (missing, damaged, or no ``atlas`` extra).
    """
    sources = () if atlas is None else (open_source(atlas),) if isinstance(atlas, str | Path) else tuple(atlas)
    _check_port(host, port)
    WARMUP.start()
    with contextlib.redirect_stdout(io.StringIO()):  # viser's banner would show the wrong URL on a busy port
        server = viser.ViserServer(host=host, port=port, label="redundancy-lab", verbose=False)
    if port != 0 and server.get_port() != port:
        real = server.get_port()
        with contextlib.redirect_stdout(io.StringIO()):
            server.stop()
        raise PortBusyError(errno.EADDRINUSE, f"port {port} on {host} is already in use (viser would have moved to {real})")
    return attach(server, host=host, atlas=sources)


def attach(server: viser.ViserServer, *, host: str | None = None, atlas: Sequence[AtlasSource] = ()) -> Dashboard:
    """Serve the dashboard on a viser server you made: every tab that connects gets a session.

    The dashboard builds each tab's GUI and scene on ``client.gui`` and ``client.scene``
    only, so whatever the server shows to all tabs (``server.scene``, ``server.gui``) stays
    yours. It turns off the server's environment map (it freezes software-rendered
    browsers) and its shadows, and starts compiling the solver in the background.

    Args:
        server: A running ``viser.ViserServer``.
        host: The host it was bound to, for :attr:`Dashboard.url` (default: ``localhost``).
        atlas: Datasets for the Atlas tab besides the bundled one (``app._atlas_source.open_source``).

    Returns:
        The dashboard; call :meth:`Dashboard.stop` to end its sessions and the server.
    """
    WARMUP.start()
    server.scene.configure_environment_map(None)
    server.scene.configure_default_lights(cast_shadow=False)
    return Dashboard(server, host or "localhost", atlas=atlas)


def serve(*, host: str = "127.0.0.1", port: int = 8080, atlas: str | Path | Sequence[AtlasSource] | None = None) -> int:
    """Serve the dashboard until interrupted; the exit status for the CLI.

    Prints the URL (the real one for ``port=0``). A busy port is an error (exit 2); so is
    an ``atlas`` dataset that cannot be read (a ``RedundancyError``, raised before serving).
    """
    try:
        dash = start(host=host, port=port, atlas=atlas)
    except PortBusyError as exc:
        print(f"redundancy-lab: error: {exc.strerror}; choose another with --port (0 picks a free one)", file=sys.stderr)
        return EXIT_PORT_BUSY
    except OSError as exc:
        print(f"redundancy-lab: error: cannot serve on {host}:{port}: {exc}", file=sys.stderr)
        return EXIT_PORT_BUSY
    print(f"redundancy-lab dashboard: {dash.url}", flush=True)
    if host in ("0.0.0.0", "::"):
        print("  (listening on all interfaces: reachable from other machines)", flush=True)
    if not WARMUP.wait(1.0):
        print("  compiling the solver in the background (first run only: 10–30 s; the page shows progress)", flush=True)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        print("redundancy-lab: stopping", file=sys.stderr)
    finally:
        dash.stop()
    return 0
