"""The page's server: one asyncio websockets server, in its own thread, that serves the page
(static HTML and script from `static/`, nothing fetched from elsewhere) over HTTP and the
person's socket at /ws.

Safe by default: it binds 127.0.0.1. On another address every request must carry the
session's token (`?token=...`, printed with the URL); the socket also refuses a page of
another origin (a web site open in the same browser cannot steer the robot). The socket reads
frames of at most MAX_BYTES; what the page sends is checked (`messages.parse`) and anything
malformed is logged and counted, never acted on.
"""

import asyncio
import hmac
import json
import secrets
import threading
from dataclasses import dataclass
from http import HTTPStatus
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

from websockets.asyncio.server import ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.frames import CloseCode
from websockets.http11 import Request, Response

from benchsuite.teleop.bridge import Bridge
from benchsuite.teleop.messages import MAX_BYTES, Command, RejectedMessage, parse

STATIC = Path(__file__).parent / "static"
FILES = {
    "/": ("index.html", "text/html"),
    "/teleop.js": ("teleop.js", "text/javascript"),
    "/teleop.css": ("teleop.css", "text/css"),
}
LOOPBACK = ("127.0.0.1", "localhost", "::1")
SEND_EVERY_S = 0.02  # how often a page's socket looks for a new state or camera frame
HEADERS = {
    "Cache-Control": "no-store",
    # blob: images are the camera's frames (--camera)
    "Content-Security-Policy": (
        "default-src 'self'; connect-src 'self' ws: wss:; img-src 'self' blob:"
    ),
    "X-Content-Type-Options": "nosniff",
}


@dataclass(frozen=True)
class Address:
    host: str
    port: int
    token: str | None  # required in every request when not None

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        query = f"?token={self.token}" if self.token else ""
        return f"http://{host}:{self.port}/{query}"


def needs_token(host: str) -> bool:
    return host not in LOOPBACK


class PageServer:
    """Start with `start()` (returns the address once bound), stop with `stop()`."""

    def __init__(self, bridge: Bridge, host: str = "127.0.0.1", port: int = 0):
        self.bridge = bridge
        self.host, self.port = host, port
        self.token = secrets.token_urlsafe(18) if needs_token(host) else None
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._run, name="teleop-server", daemon=True)
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Future | None = None
        self._error: BaseException | None = None
        self.address: Address | None = None

    def start(self, timeout: float = 10.0) -> Address:
        self._thread.start()
        if not self._ready.wait(timeout):
            raise RuntimeError("the teleoperation server did not start")
        if self._error is not None:
            raise self._error
        assert self.address is not None
        return self.address

    def stop(self) -> None:
        loop, stop = self._loop, self._stop
        if loop is not None and stop is not None and not loop.is_closed():

            def finish() -> None:
                if not stop.done():
                    stop.set_result(None)

            loop.call_soon_threadsafe(finish)
        self._thread.join(5.0)

    # --- in the server's thread ---------------------------------------------------------

    def _run(self) -> None:
        try:
            asyncio.run(self._serve())
        except BaseException as error:  # reported by start() when it fails to bind
            self._error = error
            self._ready.set()

    async def _serve(self) -> None:
        self._loop = asyncio.get_running_loop()
        self._stop = self._loop.create_future()
        async with serve(
            self._socket,
            self.host,
            self.port,
            process_request=self._request,
            max_size=MAX_BYTES,
            compression=None,
        ) as server:
            port = next(iter(server.sockets)).getsockname()[1]
            self.address = Address(self.host, port, self.token)
            self._ready.set()
            await self._stop

    def _request(self, connection: ServerConnection, request: Request) -> Response | None:
        parts = urlsplit(request.path)
        if self.token is not None:
            given = parse_qs(parts.query).get("token", [""])[0]
            if not hmac.compare_digest(given.encode(), self.token.encode()):
                return _response(HTTPStatus.FORBIDDEN, b"a token is required\n", "text/plain")
        if parts.path == "/ws":
            origin = request.headers.get("Origin")
            if origin is not None and urlsplit(origin).netloc != request.headers.get("Host"):
                return _response(HTTPStatus.FORBIDDEN, b"another origin\n", "text/plain")
            return None  # the socket's handshake goes on
        if parts.path not in FILES:
            return _response(HTTPStatus.NOT_FOUND, b"not found\n", "text/plain")
        name, kind = FILES[parts.path]
        return _response(HTTPStatus.OK, (STATIC / name).read_bytes(), kind)

    async def _socket(self, connection: ServerConnection) -> None:
        bridge = self.bridge
        bridge.page_opened()
        sender = asyncio.create_task(self._send_states(connection))
        try:
            async for message in connection:
                self._take(message)
        except ConnectionClosed as closed:
            if closed.sent is not None and closed.sent.code == CloseCode.MESSAGE_TOO_BIG:
                bridge.reject(f"a frame over {MAX_BYTES} bytes (the socket was closed)")
        finally:
            sender.cancel()
            bridge.page_closed()

    def _take(self, message: str | bytes) -> None:
        try:
            parsed = parse(message, self.bridge.action_dim)
        except RejectedMessage as error:
            self.bridge.reject(str(error))
            return
        if isinstance(parsed, Command):
            self.bridge.set_command(parsed)
        else:
            self.bridge.set_paused(parsed.kind == "pause")

    async def _send_states(self, connection: ServerConnection) -> None:
        """The state as JSON text when it changes, each new camera frame as a binary
        message (a JPEG)."""
        sent: dict | None = None
        frames = 0
        try:
            while True:
                _, state = self.bridge.state()
                if state != sent:
                    await connection.send(json.dumps(state))
                    sent = state
                number, frame = self.bridge.frame()
                if frame is not None and number != frames:
                    await connection.send(frame)
                    frames = number
                await asyncio.sleep(SEND_EVERY_S)
        except ConnectionClosed:
            return


def _response(status: HTTPStatus, body: bytes, kind: str) -> Response:
    headers = Headers({**HEADERS, "Content-Type": f"{kind}; charset=utf-8"})
    headers["Content-Length"] = str(len(body))
    return Response(status.value, status.phrase, headers, body)
