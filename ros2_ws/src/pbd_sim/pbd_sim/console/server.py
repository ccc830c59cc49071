"""
The console's web server: the page, a JSON API and server-sent events (standard library only).

    GET  /                      the page (static/index.html); /static/<file> its JS and CSS
    GET  /api/state             the session snapshot (JSON)
    GET  /events                server-sent events: ``event: state`` with the snapshot,
                                sent on connect and after every change
    GET  /image/current.png     the newest picture of the world; /image/<key>.png any kept one
    GET  /camera/current.jpg    the camera's newest frame (what the robot sees); /camera/<key>.jpg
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
it in its Host header (a DNS-rebinding page names its own host), a POST that carries an
``Origin`` must carry this server's own (``http://127.0.0.1:PORT`` or
``http://localhost:PORT``), and its Content-Type must be exactly ``application/json``
(optionally ``; charset=utf-8``): another site's page cannot send that without a CORS
preflight, which this server never grants. Every reply forbids framing
(``X-Frame-Options: DENY``, CSP ``frame-ancestors 'none'``) and sniffing.

Nothing from outside is unbounded (the limits are the constants below): the request head
must arrive within ``HEAD_TIMEOUT_S`` and fit ``MAX_HEAD`` bytes; a POST must state its
body's length (``Content-Length``: missing 411, not a plain number 400, over ``MAX_BODY``
413, all refused before a byte of the body is read), the body must arrive within
``BODY_TIMEOUT_S``, nest at most ``MAX_DEPTH`` brackets deep (counted before the parser
runs, so it never recurses that far) and each field be a scalar of at most
``MAX_FIELD_CHARS`` characters (``MAX_COMMENT_CHARS`` for a comment). A reply quotes at
most ``QUOTE_CHARS`` characters of anything it refuses. At most ``MAX_EVENT_STREAMS``
event streams are open at once and at most ``MAX_QUEUED_ACTIONS`` actions run or wait
for their thread (past either: 503 with a sentence); at most ``MAX_PENDING`` connections
may still be sending their request (past that, the one that has waited longest is
closed: it is the slow one, a page's request arrives at once). Each reply must be taken
by its client within ``WRITE_TIMEOUT_S``.

Why asyncio and not ``ThreadingHTTPServer`` (measured with tests/console/probe_console_http.py:
10 MB of ids in the snapshot, the server in a process of its own, threads and RSS from
/proc, first events read by one client thread):

- one thread per connection (the server before): 300 half-open connections made 302
  threads; 50 event streams each held a thread and serialised a snapshot of its own:
  880 MB peak RSS, first events after 11.7 s (median); with the 300 half-open
  connections as well, 352 threads, 908 MB, 15 s.
- a bounded pool (16 threads, 10 s read timeout): slow clients hold the pool's threads
  and starve the page: behind 300 half-open connections ``GET /api/state`` and all 50
  event streams got nothing within 30 s.
- this server, one event-loop thread that reads every request head and body with a
  deadline and serves every event stream (a stream costs a coroutine and a socket, not
  a thread; the snapshot is serialised once per change and its bytes written to every
  stream a chunk at a time): 300 half-open connections and 50 event streams took 3
  threads and 86 MB; the 32 admitted streams had their first event within 3 s, the 18
  others a 503, and ``GET /api/state`` answered in 0.2 s.

Only the work that may wait on the graph runs in threads: the actions on a small pool
of their own (they queue on the session's action lock anyway) and the snapshot on
another, so a slow action never delays the page's reads. Tornado (in the venv only as a
dask dependency) would give the same design on the same event loop with a ready HTTP
parser, but it is not a dependency of pbd_sim, and what the console needs of HTTP/1.1 is
little (one request per connection, a Content-Length body, no chunking; the header
block is parsed by the standard library's ``http.client.parse_headers``).
"""
from __future__ import annotations

import asyncio
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from http import HTTPStatus
import http.client
import io
import json
import logging
import re
import socket
import threading

from . import STATIC_DIR
from .console_graph import GraphError
from .images import ImageStore
from .teaching_session import ConsoleError, TeachingSession

_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
          ".css": "text/css; charset=utf-8", ".svg": "image/svg+xml", ".png": "image/png"}
MAX_HEAD = 16 * 1024          # bytes of request line and headers
MAX_BODY = 64 * 1024          # bytes of a POST body
MAX_DEPTH = 16                # nesting of JSON arrays and objects in a body
MAX_FIELD_CHARS = 128         # characters of a body's field (ids: ~25)
MAX_COMMENT_CHARS = 2000      # characters of a verdict's comment
QUOTE_CHARS = 64              # characters of a refused input quoted in a reply
MAX_MESSAGE_CHARS = 4000      # characters of a reply's sentence
HEAD_TIMEOUT_S = 10.0         # seconds for the whole request head to arrive
BODY_TIMEOUT_S = 10.0         # seconds for the whole body to arrive
WRITE_TIMEOUT_S = 10.0        # seconds for a client to take a reply or an event
MAX_EVENT_STREAMS = 32        # event streams open at once (each open page holds one)
MAX_PENDING = 128             # connections still sending their request
ACTION_THREADS = 4            # threads for POST actions (they may wait on the graph)
MAX_QUEUED_ACTIONS = 16       # POST actions running or waiting for a thread (past: 503)
KEEPALIVE_S = 10.0            # an SSE comment this often, so a closed page is noticed
WRITE_CHUNK = 256 * 1024      # bytes handed to a socket at a time (see _send)

_log = logging.getLogger(__name__)
_JSON_TYPE = re.compile(r"application/json(\s*;\s*charset=\"?utf-8\"?)?", re.IGNORECASE)
_LOCAL_HOSTS = ("127.0.0.1", "localhost", "[::1]")
_SECURITY_HEADERS = (
    ("X-Frame-Options", "DENY"),
    ("Content-Security-Policy", "default-src 'self'; style-src 'self' 'unsafe-inline'; "
                                "frame-ancestors 'none'; base-uri 'none'; form-action 'none'"),
    ("X-Content-Type-Options", "nosniff"),
    ("Referrer-Policy", "no-referrer"))
# The characters that open or close JSON strings and nesting (and escapes, inside strings).
_JSON_TOKEN = re.compile(r'[\[\]{}"\\]')


def quoted(text: str, limit: int = QUOTE_CHARS) -> str:
    """``repr`` of ``text``, or of its first ``limit`` characters and how long it was."""
    if len(text) <= limit:
        return repr(text)
    return f"{text[:limit]!r}... ({len(text)} characters)"


def json_depth(text: str, limit: int) -> int:
    """
    Return the nesting depth of the JSON ``text`` (0 for a scalar), counted up to ``limit`` + 1.

    One pass over its brackets, quotes and backslashes (brackets inside strings are
    text), stopping once past ``limit``: a deeply nested body costs a linear scan and
    never a recursion, whatever it holds.
    """
    depth = deepest = 0
    in_string, escaped = False, -1   # escaped: the position of the character a \ escapes
    for match in _JSON_TOKEN.finditer(text):
        token, at = match[0], match.start()
        if in_string:
            if at == escaped:
                continue
            if token == "\\":
                escaped = at + 1
            elif token == '"':
                in_string = False
        elif token == '"':
            in_string = True
        elif token in "[{":
            depth += 1
            deepest = max(deepest, depth)
            if deepest > limit:
                break
        elif token in "]}":
            depth -= 1
    return deepest


class Refusal(Exception):
    """A request refused with an HTTP status and a sentence."""

    def __init__(self, status: int, message: str, headers: tuple = ()):
        super().__init__(message)
        self.status, self.headers = status, headers


@dataclass
class Reply:
    """A whole reply: status, body and its type (the security headers are added to every one)."""

    status: int
    body: bytes
    content_type: str
    cache: bool = False
    headers: tuple = ()


@dataclass
class Request:
    """A request as read by the event loop: method, path, headers, body (bytes)."""

    method: str
    path: str
    headers: http.client.HTTPMessage
    body: bytes = b""


def _error_reply(status: int, message: str, headers: tuple = ()) -> Reply:
    if len(message) > MAX_MESSAGE_CHARS:
        message = message[:MAX_MESSAGE_CHARS] + "..."
    return Reply(status, json.dumps({"ok": False, "error": message}).encode(),
                 "application/json", headers=headers)


def _json_reply(status: int, data) -> Reply:
    return Reply(status, json.dumps(data).encode(), "application/json")


def _encode(reply: Reply, extra: tuple = ()) -> bytes:
    """Return the reply's bytes on the wire (HTTP/1.1, one request per connection)."""
    lines = [f"HTTP/1.1 {reply.status} {HTTPStatus(reply.status).phrase}",
             f"Content-Type: {reply.content_type}",
             f"Cache-Control: {'max-age=3600' if reply.cache else 'no-store'}",
             *(f"{k}: {v}" for k, v in _SECURITY_HEADERS + reply.headers + extra),
             "Connection: close", "Server: pbd-console/2"]
    if reply.body is not None:
        lines.append(f"Content-Length: {len(reply.body)}")
    return "\r\n".join(lines).encode("latin-1") + b"\r\n\r\n" + (reply.body or b"")


async def _send(writer: asyncio.StreamWriter, data: bytes) -> None:
    """
    Write ``data`` a chunk at a time, each taken by the client within ``WRITE_TIMEOUT_S``.

    The transport copies what the socket does not take at once; written whole, one
    snapshot would be copied once per event stream. In chunks, the streams share the
    one snapshot and each holds at most a chunk of it.
    """
    view = memoryview(data)
    for start in range(0, len(view), WRITE_CHUNK):
        writer.write(view[start:start + WRITE_CHUNK])
        await asyncio.wait_for(writer.drain(), WRITE_TIMEOUT_S)


class ConsoleServer:
    """
    The console's HTTP server on ``host:port`` (port 0: a free one) for one session.

    The socket is bound at construction (an OSError there when the port is taken);
    :meth:`serve_forever` runs the event loop in the calling thread until :meth:`stop`.
    """

    def __init__(self, session: TeachingSession, images: ImageStore,
                 host: str = "127.0.0.1", port: int = 8080, camera: ImageStore | None = None):
        self.session, self.images = session, images
        self.camera = (camera if camera is not None   # the camera's frames (JPEG)
                       else ImageStore(1, "jpg"))
        self.socket = socket.create_server((host, port), backlog=128)
        self.server_address = self.socket.getsockname()
        self.stopping = threading.Event()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._serving, self._done = threading.Event(), threading.Event()
        self._actions = ThreadPoolExecutor(ACTION_THREADS, thread_name_prefix="console-action")
        self._reads = ThreadPoolExecutor(1, thread_name_prefix="console-read")
        self._changes = 0                      # how many changes the session has announced
        self._event: tuple | None = None       # (changes, future of (version, event bytes))
        self._streams: set[asyncio.Event] = set()
        self._pending: dict[asyncio.Task, None] = {}   # connections reading, oldest first
        self._queued_actions = 0
        session.add_listener(self._notify)

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/"

    @property
    def stream_count(self) -> int:
        return len(self._streams)

    def state(self) -> dict:
        return self.session.snapshot(has_image=lambda key: key in self.images)

    # ------------------------------------------------------------------ running
    def serve_forever(self) -> None:
        """Serve until :meth:`stop` (blocking; run it in a thread of its own)."""
        self._serving.set()
        try:
            if not self.stopping.is_set():
                asyncio.run(self._serve())
        finally:
            self._done.set()

    async def _serve(self) -> None:
        self._loop = asyncio.get_running_loop()
        server = await asyncio.start_server(self._connection, sock=self.socket, limit=MAX_HEAD)
        async with server:
            while not self.stopping.is_set():
                await asyncio.sleep(0.2)
            server.close()
            for task in [t for t in asyncio.all_tasks() if t is not asyncio.current_task()]:
                task.cancel()

    def stop(self) -> None:
        """Stop serving: every connection is closed, and serve_forever returns."""
        self.stopping.set()
        self._notify()
        if self._serving.is_set():
            self._done.wait(timeout=10.0)
        self.socket.close()
        self._actions.shutdown(wait=False, cancel_futures=True)
        self._reads.shutdown(wait=False, cancel_futures=True)

    def _notify(self) -> None:
        """Wake every event stream: the session changed (called from any thread)."""
        loop = self._loop
        if loop is not None and not loop.is_closed():
            try:
                loop.call_soon_threadsafe(self._wake_streams)
            except RuntimeError:
                pass   # the loop closed meanwhile: nobody to wake

    def _wake_streams(self) -> None:
        self._changes += 1
        for changed in self._streams:
            changed.set()

    # ------------------------------------------------------------------ one connection
    async def _connection(self, reader: asyncio.StreamReader,
                          writer: asyncio.StreamWriter) -> None:
        task = asyncio.current_task()
        self._pending[task] = None
        if len(self._pending) > MAX_PENDING:
            oldest = next(iter(self._pending))
            self._pending.pop(oldest)
            oldest.cancel()
        try:
            try:
                request = await self._read(reader)
            finally:
                self._pending.pop(task, None)
            if request is None:   # the client left without a whole request
                writer.transport.abort()
                return
            if request.method == "GET" and request.path == "/events":
                return await self._events(reader, writer)
            reply = await self._answer(request)
        except Refusal as refusal:
            reply = _error_reply(refusal.status, str(refusal), refusal.headers)
        except (asyncio.CancelledError, ConnectionError):
            writer.transport.abort()
            return
        except Exception:   # a bug: say so, keep serving the others
            _log.exception("the console failed to answer a request")
            reply = _error_reply(HTTPStatus.INTERNAL_SERVER_ERROR,
                                 "the console failed; see its log")
        try:
            await _send(writer, _encode(reply))
            writer.close()
        except (asyncio.TimeoutError, ConnectionError, asyncio.CancelledError):
            writer.transport.abort()

    async def _read(self, reader: asyncio.StreamReader) -> Request | None:
        """Read and check one request (None: the client left without one); Refusal if bad."""
        try:
            head = await asyncio.wait_for(reader.readuntil(b"\r\n\r\n"), HEAD_TIMEOUT_S)
        except asyncio.IncompleteReadError:
            return None
        except asyncio.LimitOverrunError:
            raise Refusal(HTTPStatus.REQUEST_HEADER_FIELDS_TOO_LARGE,
                          f"the request head is over {MAX_HEAD} bytes") from None
        except asyncio.TimeoutError:
            raise Refusal(HTTPStatus.REQUEST_TIMEOUT,
                          f"the request head did not arrive within {HEAD_TIMEOUT_S:g} s") from None
        line, _, rest = head.partition(b"\r\n")
        parts = line.decode("latin-1").split(" ")
        if len(parts) != 3 or not parts[2].startswith("HTTP/1."):
            raise Refusal(HTTPStatus.BAD_REQUEST,
                          f"not an HTTP/1 request line: {quoted(line.decode('latin-1'))}")
        method, target, _ = parts
        try:
            headers = http.client.parse_headers(io.BytesIO(rest))
        except http.client.HTTPException:
            raise Refusal(HTTPStatus.BAD_REQUEST, "malformed request headers") from None
        request = Request(method, target.split("?", 1)[0], headers)
        self._check_host(request)
        if method == "GET":
            return request
        if method != "POST":
            raise Refusal(HTTPStatus.METHOD_NOT_ALLOWED,
                          f"the console answers GET and POST, not {quoted(method)}",
                          (("Allow", "GET, POST"),))
        self._check_post(request)
        length = int(headers["Content-Length"])
        try:
            request.body = await asyncio.wait_for(reader.readexactly(length), BODY_TIMEOUT_S)
        except asyncio.IncompleteReadError:
            return None
        except asyncio.TimeoutError:
            raise Refusal(HTTPStatus.REQUEST_TIMEOUT, f"the {length}-byte body did not arrive "
                                                      f"within {BODY_TIMEOUT_S:g} s") from None
        return request

    def _check_host(self, request: Request) -> None:
        host = (request.headers.get("Host") or "").rsplit(":", 1)[0]
        if host not in _LOCAL_HOSTS:
            raise Refusal(HTTPStatus.FORBIDDEN,
                          f"the console answers only http://127.0.0.1, not {quoted(host)}")

    def _check_post(self, request: Request) -> None:
        """Origin, Content-Type and Content-Length of a POST, before its body is read."""
        headers, port = request.headers, self.server_address[1]
        origin = headers.get("Origin")
        if origin is not None and origin not in (f"http://127.0.0.1:{port}",
                                                 f"http://localhost:{port}"):
            raise Refusal(HTTPStatus.FORBIDDEN, f"the console acts only for its own page "
                                                f"(http://127.0.0.1:{port}), not for "
                                                f"{quoted(origin)}")
        if not _JSON_TYPE.fullmatch((headers.get("Content-Type") or "").strip()):
            raise Refusal(HTTPStatus.UNSUPPORTED_MEDIA_TYPE,
                          "send actions as Content-Type: application/json")
        lengths = headers.get_all("Content-Length") or []
        if headers.get("Transfer-Encoding") is not None or not lengths:
            raise Refusal(HTTPStatus.LENGTH_REQUIRED,
                          "send the body with a Content-Length (no chunked bodies)")
        if len(lengths) > 1 or not re.fullmatch(r"[0-9]{1,12}", lengths[0].strip()):
            raise Refusal(HTTPStatus.BAD_REQUEST,
                          f"bad Content-Length {quoted(', '.join(lengths))}: "
                          f"one number of bytes expected")
        if int(lengths[0]) > MAX_BODY:
            raise Refusal(HTTPStatus.REQUEST_ENTITY_TOO_LARGE,
                          f"request body too large ({int(lengths[0])} bytes; "
                          f"at most {MAX_BODY})")

    # ------------------------------------------------------------------ answers
    async def _answer(self, request: Request) -> Reply:
        loop = asyncio.get_running_loop()
        if request.method == "POST":
            if self._queued_actions >= MAX_QUEUED_ACTIONS:
                raise Refusal(HTTPStatus.SERVICE_UNAVAILABLE,
                              f"the console is busy with {self._queued_actions} actions; "
                              f"try again when the robot has answered")
            self._queued_actions += 1
            try:
                return await loop.run_in_executor(self._actions, self._act, request)
            finally:
                self._queued_actions -= 1
        if request.path == "/api/state":
            return _json_reply(HTTPStatus.OK, await loop.run_in_executor(self._reads, self.state))
        return self._get(request.path)

    def _get(self, path: str) -> Reply:
        """GET of the page, its files and the pictures (all in memory or small files)."""
        if path in ("/", "/index.html"):
            return self._static("index.html")
        if path.startswith("/static/"):
            return self._static(path[len("/static/"):])
        match = re.fullmatch(r"/(image|camera)/(current|\d{1,20})\.(png|jpg)", path)
        store = None if not match else self.images if match[1] == "image" else self.camera
        if store is not None and match[3] == store.suffix:
            which = match[2]
            key = store.latest if which == "current" else which
            png = store.get(key) if key else None
            if png is None:
                return _error_reply(HTTPStatus.NOT_FOUND, f"no picture {which!r} (yet)")
            # a picture never changes under its key; "current" does
            return Reply(HTTPStatus.OK, png, store.content_type, cache=which != "current")
        return _error_reply(HTTPStatus.NOT_FOUND, f"no such page: {quoted(path)}")

    def _static(self, name: str) -> Reply:
        # Only plain file names of the static folder: no sub-folders, no "..".
        if not re.fullmatch(r"[A-Za-z0-9_-]+\.[a-z]+", name) or not (STATIC_DIR / name).is_file():
            return _error_reply(HTTPStatus.NOT_FOUND, f"no such file: {quoted(name)}")
        suffix = "." + name.rsplit(".", 1)[1]
        return Reply(HTTPStatus.OK, (STATIC_DIR / name).read_bytes(),
                     _TYPES.get(suffix, "application/octet-stream"))

    def _act(self, request: Request) -> Reply:
        """Run a POST's action (in an action thread: it may wait on the graph)."""
        action = _ACTIONS.get(request.path)
        if action is None:
            return _error_reply(HTTPStatus.NOT_FOUND, f"no such action: {quoted(request.path)}")
        try:
            message = action(self.session, _body(request.body))
        except ConsoleError as err:
            return _error_reply(HTTPStatus.BAD_REQUEST, str(err))
        except GraphError as err:
            return _error_reply(HTTPStatus.SERVICE_UNAVAILABLE, f"the robot's graph failed: {err}")
        return _json_reply(HTTPStatus.OK, {"ok": True, "message": message})

    # ------------------------------------------------------------------ event streams
    def _state_event(self) -> tuple[int, bytes]:
        state = self.state()
        return state["version"], b"event: state\ndata: " + json.dumps(state).encode() + b"\n\n"

    async def _event_bytes(self) -> tuple[int, bytes]:
        """
        Return the newest snapshot as an SSE event, serialised once per change for all streams.

        Streams that ask after the same change share one serialisation (one future), so
        50 streams cost one copy of the snapshot, not 50.
        """
        if (self._event is None or self._event[0] != self._changes
                or self._event[1].done() and (self._event[1].cancelled()
                                              or self._event[1].exception() is not None)):
            loop = asyncio.get_running_loop()
            self._event = (self._changes, loop.run_in_executor(self._reads, self._state_event))
        # shield: a stream that is closed while waiting must not cancel the others' future
        return await asyncio.shield(self._event[1])

    async def _events(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        """
        Serve one event stream until its page closes it (or stops reading, or the server stops).

        A page sends nothing after its request, so the end of its input (or anything it
        sends) means it is gone: its place among the streams is freed at once, not at
        the next write.
        """
        if len(self._streams) >= MAX_EVENT_STREAMS:
            raise Refusal(HTTPStatus.SERVICE_UNAVAILABLE,
                          f"too many event streams open ({MAX_EVENT_STREAMS}): close a console "
                          f"tab and reload this one")
        changed = asyncio.Event()
        self._streams.add(changed)
        gone = asyncio.ensure_future(reader.read(1024))
        try:
            await _send(writer, _encode(Reply(HTTPStatus.OK, None, "text/event-stream")))
            sent = None
            while not self.stopping.is_set() and not gone.done():
                changed.clear()
                version, data = await self._event_bytes()
                await _send(writer, data if version != sent else b": keepalive\n\n")
                sent = version
                change = asyncio.ensure_future(changed.wait())
                await asyncio.wait((change, gone), timeout=KEEPALIVE_S,
                                   return_when=asyncio.FIRST_COMPLETED)
                change.cancel()
            writer.close()
        except (asyncio.TimeoutError, ConnectionError, asyncio.CancelledError):
            writer.transport.abort()   # the page stopped reading, or the server stops
        finally:
            gone.cancel()
            self._streams.discard(changed)


def _body(raw: bytes) -> dict:
    """Return the POST body: a JSON object of bounded scalars ({} if empty); else ConsoleError."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConsoleError(f"the request body is not UTF-8: {err.reason} at byte "
                           f"{err.start}") from None
    if not text.strip():
        return {}
    if json_depth(text, MAX_DEPTH) > MAX_DEPTH:
        raise ConsoleError(f"the request body nests deeper than {MAX_DEPTH} levels")
    try:
        body = json.loads(text)
    except ValueError as err:   # JSONDecodeError, or an integer of too many digits
        raise ConsoleError(f"the request body is not JSON: {quoted(str(err))}") from None
    if not isinstance(body, dict):
        raise ConsoleError("the request body must be a JSON object")
    for key, value in body.items():
        if isinstance(value, (dict, list)):
            raise ConsoleError(f"field {quoted(key)} must be text, a number or true/false")
        text = value if isinstance(value, str) else json.dumps(value)
        limit = MAX_COMMENT_CHARS if key == "comment" else MAX_FIELD_CHARS
        if len(key) > MAX_FIELD_CHARS or len(text) > limit:
            raise ConsoleError(f"field {quoted(key)} is too long ({len(text)} characters; at "
                               f"most {limit}): {quoted(text)}")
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
