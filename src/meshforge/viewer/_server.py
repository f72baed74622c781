"""A small HTTP server on the loopback interface that serves one viewer page and its buffers.

Routes: ``/`` the page, ``/scene.json`` the scene's metadata, ``/mesh/<i>/<buffer>`` the
geometry, ``/info/<i>.json`` the info summary, ``/field/<name>.json`` and
``/field/<name>/<i>`` a field's range and values.  It binds to 127.0.0.1 only and answers only
requests whose ``Host`` header names the loopback address, so a web page elsewhere cannot read
the meshes through a rebound host name.
"""

from __future__ import annotations

import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from urllib.parse import unquote, urlsplit

from ..errors import MeshError
from ._scene import Scene, json_text

__all__ = ["ViewerServer", "LOOPBACK"]

LOOPBACK = "127.0.0.1"
_LOCAL_HOSTS = ("127.0.0.1", "localhost", "[::1]")


class ViewerServer:
    """The viewer page of ``scene`` served on ``http://127.0.0.1:<port>/``.

    ``port=0`` picks a free port.  Use as a context manager, or call :meth:`start` (a
    background thread) and :meth:`close`; :meth:`serve_forever` serves in the calling thread.
    """

    def __init__(self, scene: Scene, page: str, *, port: int = 0):
        self.scene, self.page = scene, page.encode()
        handler = type("Handler", (_Handler,), {"viewer": self})
        try:
            self._http = ThreadingHTTPServer((LOOPBACK, int(port)), handler)
        except OSError as error:
            raise MeshError(f"cannot listen on {LOOPBACK}:{port}: {error.strerror or error} "
                            "(choose another --port, or 0 for any free one)") from None
        self._http.daemon_threads = True
        self._thread: threading.Thread | None = None

    @property
    def port(self) -> int:
        return self._http.server_address[1]

    @property
    def url(self) -> str:
        return f"http://{LOOPBACK}:{self.port}/"

    def start(self) -> "ViewerServer":
        self._thread = threading.Thread(target=self._http.serve_forever, name="meshforge-viewer", daemon=True)
        self._thread.start()
        return self

    def serve_forever(self) -> None:
        try:
            self._http.serve_forever()
        finally:
            self._http.server_close()

    def close(self) -> None:
        if self._thread is not None:
            self._http.shutdown()
            self._thread.join()
            self._thread = None
        self._http.server_close()

    def __enter__(self) -> "ViewerServer":
        return self.start() if self._thread is None else self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _Handler(BaseHTTPRequestHandler):
    viewer: ViewerServer
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: object) -> None:  # quiet: the command prints the address once
        pass

    def do_GET(self) -> None:  # noqa: N802 (the name http.server calls)
        host = (self.headers.get("Host") or "").rsplit(":", 1)[0]
        if host not in _LOCAL_HOSTS:
            return self._send(403, b"the meshforge viewer answers on the loopback address only", "text/plain")
        path = unquote(urlsplit(self.path).path)
        parts = [p for p in path.split("/") if p]
        scene = self.viewer.scene
        try:
            if not parts or parts == ["index.html"]:
                return self._send(200, self.viewer.page, "text/html; charset=utf-8")
            if parts == ["scene.json"]:
                return self._json(scene.meta())
            if len(parts) == 3 and parts[0] == "mesh":
                return self._send(200, scene.geometry(int(parts[1]), parts[2]), "application/octet-stream")
            if len(parts) == 2 and parts[0] == "info" and parts[1].endswith(".json"):
                return self._json(scene.info(int(parts[1][:-5])))
            if len(parts) == 2 and parts[0] == "field" and parts[1].endswith(".json"):
                return self._json(scene.field_meta(parts[1][:-5]))
            if len(parts) == 3 and parts[0] == "field":
                return self._send(200, scene.field(parts[1])["buffers"][int(parts[2])], "application/octet-stream")
        except (KeyError, IndexError, ValueError):
            pass
        except MeshError as error:  # a field this mesh cannot show: the page reports the message
            return self._send(422, str(error).encode(), "text/plain; charset=utf-8")
        return self._send(404, b"not found", "text/plain")

    def _json(self, value: object) -> None:
        self._send(200, json_text(value).encode(), "application/json")

    def _send(self, status: int, body: bytes, kind: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        try:
            self.wfile.write(body)
        except (BrokenPipeError, ConnectionResetError):  # the page was closed mid-transfer
            pass
