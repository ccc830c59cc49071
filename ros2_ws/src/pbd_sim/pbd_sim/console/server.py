"""
The console's web server: the page, a JSON API and server-sent events (standard library only).

    GET  /                      the page (static/index.html); /static/<file> its JS and CSS
    GET  /api/state             the session snapshot (JSON)
    GET  /events                server-sent events: ``event: state`` with the snapshot,
                                sent on connect and after every change
    GET  /image/current.png     the newest picture of the world; /image/<key>.png any kept one
    POST /api/move              {"block": "block_0", "place": "place_2"}
    POST /api/undo, /api/finish, /api/new_scene            (no body)
    POST /api/judge             {"execution_id": "exec-1", "correct": true, "comment": ""}
                                (a wrong verdict carries the execution's pending corrections)
    POST /api/correct           {"execution_id": "exec-1", "block": "b2", "place": "p1"}
    POST /api/clear_corrections {"execution_id": "exec-1"}
    POST /api/answer            {"question_id": "question-001", "answer": "mistake"}
    POST /api/retract           {"demonstration_id": "demo-scene-seed1", "block": "",
                                 "restore": false}   (block "": the whole demonstration)
    POST /api/stop              (no body) stop the robot's execution after the current block

A POST answers ``200 {"ok": true, "message": ...}``, ``400 {"ok": false, "error": ...}``
for bad input (nothing changed), or ``503`` when the graph did not answer. Every
connected page gets the new snapshot through its event stream, so two tabs stay equal.

Only this machine's pages may act: the server listens on 127.0.0.1, a request must name
it in its Host header (a DNS-rebinding page names its own host), and a POST must be
``application/json`` (another site's page cannot send that without a CORS preflight,
which this server never grants).
"""
from __future__ import annotations

from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
import json
import queue
import re
import threading

from . import STATIC_DIR
from .images import ImageStore
from .teaching_session import ConsoleError, GraphError, TeachingSession

_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
          ".css": "text/css; charset=utf-8", ".svg": "image/svg+xml", ".png": "image/png"}
_MAX_BODY = 64 * 1024
KEEPALIVE_S = 10.0   # an SSE comment this often, so a closed page is noticed


class Broadcaster:
    """Hands every change to each connected event stream (one queue per stream)."""

    def __init__(self):
        self._queues: list[queue.Queue] = []
        self._lock = threading.Lock()

    def subscribe(self) -> queue.Queue:
        q: queue.Queue = queue.Queue(maxsize=100)
        with self._lock:
            self._queues.append(q)
        return q

    def unsubscribe(self, q: queue.Queue) -> None:
        with self._lock:
            if q in self._queues:
                self._queues.remove(q)

    def notify(self) -> None:
        with self._lock:
            for q in self._queues:
                try:
                    q.put_nowait(True)
                except queue.Full:
                    pass   # that stream is behind; it will send the newest state anyway

    @property
    def count(self) -> int:
        with self._lock:
            return len(self._queues)


class ConsoleServer(ThreadingHTTPServer):
    """A ThreadingHTTPServer bound to ``host:port`` (port 0: a free one) for one session."""

    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, session: TeachingSession, images: ImageStore,
                 host: str = "127.0.0.1", port: int = 8080):
        self.session, self.images = session, images
        self.broadcaster = Broadcaster()
        self.stopping = threading.Event()
        session.add_listener(self.broadcaster.notify)
        super().__init__((host, port), _Handler)

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/"

    def state(self) -> dict:
        return self.session.snapshot(has_image=lambda key: key in self.images)

    def stop(self) -> None:
        self.stopping.set()
        self.broadcaster.notify()
        self.shutdown()
        self.server_close()


class _Handler(BaseHTTPRequestHandler):
    server: ConsoleServer
    server_version = "pbd-console/1"

    def log_message(self, format, *args):  # noqa: A002 - the base class's name
        pass  # the node logs what matters; one line per request would drown it

    # ------------------------------------------------------------------ replies
    def _send(self, status: int, body: bytes, content_type: str, cache: bool = False) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "max-age=3600" if cache else "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, status: int, data) -> None:
        self._send(status, json.dumps(data).encode(), "application/json")

    def _error(self, status: int, message: str) -> None:
        self._json(status, {"ok": False, "error": message})

    # ------------------------------------------------------------------ GET
    def _local_host(self) -> bool:
        host = (self.headers.get("Host") or "").rsplit(":", 1)[0]
        if host in ("127.0.0.1", "localhost", "[::1]"):
            return True
        self._error(HTTPStatus.FORBIDDEN,
                    f"the console answers only http://127.0.0.1, not {host!r}")
        return False

    def do_GET(self):  # noqa: N802 - http.server's name
        if not self._local_host():
            return
        path = self.path.split("?", 1)[0]
        if path in ("/", "/index.html"):
            return self._static("index.html")
        if path.startswith("/static/"):
            return self._static(path[len("/static/"):])
        if path == "/api/state":
            return self._json(HTTPStatus.OK, self.server.state())
        if path == "/events":
            return self._events()
        match = re.fullmatch(r"/image/(current|\d+)\.png", path)
        if match:
            key = self.server.images.latest if match[1] == "current" else match[1]
            png = self.server.images.get(key) if key else None
            if png is None:
                return self._error(HTTPStatus.NOT_FOUND, f"no picture {match[1]!r} (yet)")
            # a picture never changes under its key; "current" does
            return self._send(HTTPStatus.OK, png, "image/png", cache=match[1] != "current")
        self._error(HTTPStatus.NOT_FOUND, f"no such page: {path}")

    def _static(self, name: str) -> None:
        # Only plain file names of the static folder: no sub-folders, no "..".
        if not re.fullmatch(r"[A-Za-z0-9_-]+\.[a-z]+", name) or not (STATIC_DIR / name).is_file():
            return self._error(HTTPStatus.NOT_FOUND, f"no such file: {name}")
        suffix = "." + name.rsplit(".", 1)[1]
        self._send(HTTPStatus.OK, (STATIC_DIR / name).read_bytes(),
                   _TYPES.get(suffix, "application/octet-stream"))

    def _events(self) -> None:
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Connection", "close")
        self.end_headers()
        changes = self.server.broadcaster.subscribe()
        try:
            sent = None
            while not self.server.stopping.is_set():
                state = self.server.state()
                if state["version"] != sent:
                    self.wfile.write(b"event: state\ndata: " + json.dumps(state).encode()
                                     + b"\n\n")
                    sent = state["version"]
                else:
                    self.wfile.write(b": keepalive\n\n")
                self.wfile.flush()
                try:
                    changes.get(timeout=KEEPALIVE_S)
                    while not changes.empty():   # coalesce a burst into one snapshot
                        changes.get_nowait()
                except queue.Empty:
                    pass
        except (BrokenPipeError, ConnectionResetError):
            pass   # the page was closed
        finally:
            self.server.broadcaster.unsubscribe(changes)

    # ------------------------------------------------------------------ POST
    def do_POST(self):  # noqa: N802
        if not self._local_host():
            return
        if not (self.headers.get("Content-Type") or "").startswith("application/json"):
            return self._error(HTTPStatus.UNSUPPORTED_MEDIA_TYPE,
                               "send actions as Content-Type: application/json")
        path = self.path.split("?", 1)[0]
        if path not in _ACTIONS:
            return self._error(HTTPStatus.NOT_FOUND, f"no such action: {path}")
        try:
            body = self._body()
            message = _ACTIONS[path](self.server.session, body)
        except ConsoleError as err:
            return self._error(HTTPStatus.BAD_REQUEST, str(err))
        except GraphError as err:
            return self._error(HTTPStatus.SERVICE_UNAVAILABLE, f"the robot's graph failed: {err}")
        self._json(HTTPStatus.OK, {"ok": True, "message": message})

    def _body(self) -> dict:
        try:
            length = int(self.headers.get("Content-Length") or 0)
        except ValueError:
            raise ConsoleError("bad Content-Length header") from None
        if length > _MAX_BODY:
            raise ConsoleError(f"request body too large ({length} bytes)")
        raw = self.rfile.read(length) if length else b""
        if not raw.strip():
            return {}
        try:
            body = json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise ConsoleError(f"the request body is not JSON: {err}") from None
        if not isinstance(body, dict):
            raise ConsoleError("the request body must be a JSON object")
        return body


# Each action: the session's request with the body's fields (the session checks them).
_ACTIONS = {
    "/api/move": lambda s, body: s.move(body.get("block"), body.get("place")),
    "/api/undo": lambda s, body: s.undo(),
    "/api/finish": lambda s, body: s.finish(),
    "/api/new_scene": lambda s, body: s.new_scene(),
    "/api/judge": lambda s, body: s.judge(body.get("execution_id"), body.get("correct"),
                                          body.get("comment", "")),
    "/api/correct": lambda s, body: s.correct(body.get("execution_id"), body.get("block"),
                                              body.get("place")),
    "/api/clear_corrections": lambda s, body: s.clear_corrections(body.get("execution_id")),
    "/api/answer": lambda s, body: s.answer(body.get("question_id"), body.get("answer")),
    "/api/stop": lambda s, body: s.stop(),
    "/api/retract": lambda s, body: s.retract(body.get("demonstration_id"), body.get("block", ""),
                                              body.get("restore", False)),
}
