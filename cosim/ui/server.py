"""The page's web server and who may use it: a Bokeh server on its own thread.

Listening on loopback (the default, ``127.0.0.1:8050``) needs no token. Listening on
any other address requires one (random unless given, printed at start): the page is
only served to a request carrying ``?token=TOKEN`` (otherwise HTTP 403), and the
document of a session is only built with its controls (the e-stop) when the
arguments of the page request that created it carried the token. Sessions are
signed (a random secret per server), so a session cannot be opened on the
websocket without a page request; the e-stop callback runs on the server and
checks its session was authorised. BokehJS is served by this server
(``/static/``), never from a CDN, so the page works with no internet.
"""

from __future__ import annotations

import asyncio
import hmac
import ipaddress
import secrets
import socket
import threading
from typing import Callable

from ..errors import UserError

DEFAULT_LISTEN = "127.0.0.1:8050"
DENIED_PATH = "/denied"


def parse_listen(text: str, where: str = "--listen") -> tuple[str, int]:
    """``HOST:PORT`` (``[v6]:PORT``) -> (host, port); a located UserError otherwise."""
    host, sep, port = str(text).rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise UserError(f"expected HOST:PORT (e.g. {DEFAULT_LISTEN}), got {text!r}", where)
    return host, int(port)


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def token_ok(given, token: str | None) -> bool:
    """``given`` (str, bytes or a list of them, as in request arguments) is ``token``."""
    if token is None:
        return True
    if isinstance(given, (list, tuple)):
        given = given[0] if given else None
    if isinstance(given, bytes):
        given = given.decode("utf-8", "replace")
    return isinstance(given, str) and hmac.compare_digest(given.encode(), token.encode())


def session_authorised(doc, token: str | None) -> bool:
    """Whether the page request that created ``doc``'s session carried ``token``."""
    if token is None:
        return True
    ctx = doc.session_context
    request = getattr(ctx, "request", None) if ctx is not None else None
    args = getattr(request, "arguments", None) or {}
    return token_ok(args.get("token"), token)


def _auth_provider(token: str):
    from bokeh.server.auth_provider import AuthProvider
    from bokeh.server.views.ws import WSHandler
    from tornado.web import HTTPError, RequestHandler

    class Denied(RequestHandler):
        def get(self):
            self.set_status(403)
            self.write("403: this page needs ?token=TOKEN (printed by cosim ui at start)\n")

    def get_user(handler):
        if isinstance(handler, WSHandler):     # the signed session token decides
            return "session"
        if not token_ok(handler.get_argument("token", None), token):
            raise HTTPError(403, reason="token required")   # at once, no redirect
        return "viewer"

    class TokenAuth(AuthProvider):
        get_user = property(lambda self: get_user)
        login_url = property(lambda self: DENIED_PATH)
        login_handler = property(lambda self: Denied)

    return TokenAuth()


class UiServer:
    """Serve ``make_doc(doc)`` (a Bokeh application function) at ``/`` on ``listen``.

    ``token``: required on the page request; None on loopback means none needed, and a
    non-loopback address without one gets a random token. ``where``: the option named
    in errors (``--listen``; its token option is named alike). ``start()`` returns once the
    server listens; ``stop()`` ends it and its thread.
    """

    def __init__(self, make_doc: Callable, listen: str = DEFAULT_LISTEN,
                 token: str | None = None, where: str = "--listen"):
        self.where = where
        self.host, self.port = parse_listen(listen, where)
        if token is None and not is_loopback(self.host):
            token = secrets.token_urlsafe(16)
        if token is not None and (not token or not token.isprintable() or " " in token):
            raise UserError("the token must be printable text without spaces",
                            where.replace("listen", "token"))
        self.token = token
        self.make_doc = make_doc
        self._thread: threading.Thread | None = None
        self._loop = self._server = None
        self._error: BaseException | None = None

    @property
    def url(self) -> str:
        host = self.host if self.host not in ("0.0.0.0", "::") else socket.gethostname()
        host = f"[{host}]" if ":" in host else host
        query = f"/?token={self.token}" if self.token else "/"
        return f"http://{host}:{self.port}{query}"

    def _origins(self) -> list[str]:
        p = self.port
        if self.host in ("0.0.0.0", "::"):
            return [f"*.*.*.*:{p}", f"localhost:{p}", f"{socket.gethostname()}:{p}",
                    f"{socket.getfqdn()}:{p}"]
        names = {self.host, "localhost", "127.0.0.1"} if is_loopback(self.host) else {self.host}
        return [f"{n}:{p}" for n in sorted(names)]

    def start(self) -> "UiServer":
        from bokeh.application import Application
        from bokeh.application.handlers.function import FunctionHandler
        from bokeh.server.server import Server
        from tornado.ioloop import IOLoop
        if self.port == 0:                     # the origins name the port: choose it now
            from ..bus.session import free_port
            self.port = free_port(self.host)
        ready = threading.Event()
        app = Application(FunctionHandler(self.make_doc))
        options = dict(port=self.port, address=self.host, num_procs=1,
                       allow_websocket_origin=self._origins(),
                       sign_sessions=True, secret_key=secrets.token_urlsafe(32),
                       generate_session_ids=True, keep_alive_milliseconds=5000,
                       check_unused_sessions_milliseconds=5000,
                       unused_session_lifetime_milliseconds=10000)
        if self.token is not None:
            options["auth_provider"] = _auth_provider(self.token)

        def serve():
            asyncio.set_event_loop(asyncio.new_event_loop())
            loop = self._loop = IOLoop.current()
            try:
                self._server = Server({"/": app}, io_loop=loop, **options)
                self._server.start()
            except BaseException as e:  # noqa: BLE001 - reported by start()
                self._error = e
                ready.set()
                return
            ready.set()
            loop.start()
            loop.close(all_fds=True)

        self._thread = threading.Thread(target=serve, name="cosim-ui", daemon=True)
        self._thread.start()
        ready.wait(30)
        if self._error is not None:
            e, self._error = self._error, None
            reason = getattr(e, "strerror", None) or e
            raise UserError(f"cannot serve the page on {self.host}:{self.port}: {reason}",
                            self.where) from None
        return self

    def stop(self) -> None:
        loop, server = self._loop, self._server
        if loop is None:
            return
        self._loop = None

        def down():
            try:
                server.stop()
            finally:
                loop.stop()
        loop.add_callback(down)
        if self._thread is not None:
            self._thread.join(10)
