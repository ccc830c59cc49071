"""
The console's HTTP server against hostile and broken clients, over raw sockets on 127.0.0.1.

Each test speaks HTTP by hand (a socket, bytes, a bounded wait for the reply), because
the point is what a client that no library would send gets: a negative or missing
Content-Length, a body nested 30,000 deep, a foreign Origin, hundreds of connections
that never finish their request, more event streams than any person opens. The server
runs in this process (over the fake graph of test_console_requests.py), so its threads
can be counted. Every wait is bounded; no test asserts on speed.
"""
from __future__ import annotations

import json
import select
import socket
import threading
import time

import pytest

from pbd_sim.console import server as console_server
from pbd_sim.console.teaching_session import TeachingSession
from test_console_requests import FakeGraph, serving

WAIT_S = 30.0   # the bound on every wait for a reply (a hang fails the test, it does not block)
MORE_THREADS = 8   # threads the server may add whatever the clients do (its pools: 4 + 1)


@pytest.fixture
def console():
    graph = FakeGraph()
    with serving(TeachingSession(graph, seed=3), join_s=WAIT_S) as server:
        yield graph, server


def connect(server, timeout=WAIT_S) -> socket.socket:
    return socket.create_connection(server.server_address[:2], timeout=timeout)


def receive(sock: socket.socket, limit_s: float = WAIT_S) -> bytes:
    """Everything the server sends until it closes (or ``limit_s`` passes: then what came)."""
    sock.settimeout(limit_s)
    deadline, data = time.monotonic() + limit_s, b""
    try:
        while time.monotonic() < deadline:
            chunk = sock.recv(1 << 16)
            if not chunk:
                break
            data += chunk
    except OSError:   # a time-out, or the server reset the connection: what came so far
        pass
    return data


def exchange(server, head: str, body: bytes = b"", limit_s: float = WAIT_S) -> bytes:
    with connect(server) as sock:
        sock.sendall(head.encode("latin-1") + body)
        return receive(sock, limit_s)


def post_head(server, action: str, length=None, content_type="application/json",
              extra: str = "") -> str:
    port = server.server_address[1]
    length_line = "" if length is None else f"Content-Length: {length}\r\n"
    return (f"POST /api/{action} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n"
            f"Content-Type: {content_type}\r\n{length_line}{extra}\r\n")


def parse(reply: bytes) -> tuple[int, dict, bytes]:
    """Status, headers (lower-case names) and body of a whole reply; status 0 if none came."""
    if not reply.startswith(b"HTTP/1."):
        return 0, {}, b""
    head, _, body = reply.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    headers = {k.strip().lower(): v.strip() for k, _, v in
               (line.partition(":") for line in lines[1:])}
    return int(lines[0].split()[1]), headers, body


def post(server, action: str, body: bytes, **kwargs) -> tuple[int, dict, bytes]:
    return parse(exchange(server, post_head(server, action, len(body), **kwargs), body))


def get(server, path: str) -> tuple[int, dict, bytes]:
    port = server.server_address[1]
    return parse(exchange(server, f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n"))


def error_of(body: bytes) -> str:
    reply = json.loads(body)
    assert reply["ok"] is False
    return reply["error"]


def test_content_length_must_be_a_plain_number_within_the_limit(console):
    """Missing 411, negative or not a number 400, too large 413: none waits for a body."""
    graph, server = console
    body = b'{"block": "b0", "place": "p0"}'
    cases = [(None, 411, "Content-Length"), ("-1", 400, "bad Content-Length '-1'"),
             ("abc", 400, "bad Content-Length"), ("+5", 400, "bad Content-Length"),
             (str(50 << 20), 413, "too large")]
    for length, status, expected in cases:
        # The body is sent but the connection is held open: a server that waits to read
        # a body of unknown length never answers.
        with connect(server) as sock:
            sock.sendall(post_head(server, "move", length).encode() + body)
            code, _, reply = parse(receive(sock))
        assert code == status, (length, code)
        assert expected in error_of(reply), (length, reply)
    code, _, reply = parse(exchange(server, post_head(server, "move", 2, extra=(
        "Transfer-Encoding: chunked\r\n")), b"{}"))
    assert code == 411
    assert graph.calls == []   # nothing reached the session


def test_a_refused_body_is_not_read(console):
    """The 413 arrives while the 50 MB the header announces have not been sent."""
    _, server = console
    with connect(server) as sock:
        sock.sendall(post_head(server, "judge", 50 << 20).encode() + b'{"execution_id": "')
        code, _, reply = parse(receive(sock))
    assert code == 413 and "at most 65536" in error_of(reply)


def test_a_client_that_never_finishes_its_request_is_timed_out(console, monkeypatch):
    # (raising=False: a server without these constants fails below, by waiting forever)
    monkeypatch.setattr(console_server, "HEAD_TIMEOUT_S", 1.0, raising=False)
    monkeypatch.setattr(console_server, "BODY_TIMEOUT_S", 1.0, raising=False)
    _, server = console
    with connect(server) as sock:   # half a head
        sock.sendall(b"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\n")
        code, _, reply = parse(receive(sock))
    assert code == 408 and "did not arrive within 1 s" in error_of(reply)
    with connect(server) as sock:   # a head, and half the body it announces
        sock.sendall(post_head(server, "move", 30).encode() + b'{"block": ')
        code, _, reply = parse(receive(sock))
    assert code == 408 and "30-byte body" in error_of(reply)


def test_hundreds_of_half_open_connections_take_no_threads_and_starve_nothing(console):
    _, server = console
    threads = threading.active_count()
    idle = [connect(server) for _ in range(300)]
    try:
        for sock in idle[:100]:   # some send half a head, the others nothing at all
            sock.sendall(b"POST /api/move HTTP/1.1\r\n")
        code, _, body = get(server, "/api/state")
        assert code == 200 and "phase" in json.loads(body)
        assert threading.active_count() - threads <= MORE_THREADS
        try:   # past the bound, the connection that waited longest was closed
            assert idle[0].recv(1) == b""
        except ConnectionResetError:
            pass
    finally:
        for sock in idle:
            sock.close()


def test_a_deeply_nested_body_is_refused_before_it_is_parsed(console):
    graph, server = console
    for body in (b"[" * 30000 + b"]" * 30000, b'{"block": ' + b"[" * 30000 + b"]" * 30000 + b"}"):
        code, _, reply = post(server, "move", body)
        assert code == 400 and "nests deeper than 16 levels" in error_of(reply)
    # an unterminated string of escaped quotes: one linear scan, then the parser's refusal
    code, _, reply = post(server, "move", b'{"block": "' + b'\\"' * 30000)
    assert code == 400 and "not JSON" in error_of(reply)
    # brackets inside strings are text, not nesting
    code, _, reply = post(server, "move", json.dumps({"block": "[" * 100, "place": "p0"}).encode())
    assert code == 400 and "no demonstration in progress" in error_of(reply)
    assert graph.calls == []


def test_only_the_consoles_own_origin_and_exact_json_may_act(console):
    graph, server = console
    port = server.server_address[1]
    for origin in ("http://evil.example", "null", f"http://127.0.0.1:{port + 1}",
                   f"https://127.0.0.1:{port}"):
        code, _, reply = post(server, "new_scene", b"{}", extra=f"Origin: {origin}\r\n")
        assert code == 403 and "acts only for its own page" in error_of(reply), origin
    for content_type in ("application/jsonx", "application/json-patch+json",
                         "text/plain; application/json", "application/json; charset=latin-1"):
        code, _, _ = post(server, "new_scene", b"{}", content_type=content_type)
        assert code == 415, content_type
    assert graph.calls == []
    for origin, content_type in ((f"http://127.0.0.1:{port}", "application/json"),
                                 (f"http://localhost:{port}", "application/json; charset=utf-8")):
        code, _, reply = post(server, "new_scene", b"{}", content_type=content_type,
                              extra=f"Origin: {origin}\r\n")
        assert code == 200 and json.loads(reply)["ok"] is True
    assert [c[0] for c in graph.calls] == ["reset", "reset"]


def test_every_reply_forbids_framing_and_sniffing(console):
    _, server = console
    replies = [get(server, "/"), get(server, "/static/console.js"), get(server, "/api/state"),
               get(server, "/nope"), post(server, "move", b"{}"),
               post(server, "move", b"{}", content_type="text/plain")]
    with connect(server) as sock:   # the event stream: its head only
        sock.sendall(b"GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        data = b""
        while b"\r\n\r\n" not in data:
            chunk = sock.recv(1 << 16)
            assert chunk, "the event stream closed before its head"
            data += chunk
        replies.append(parse(data))
    for code, headers, _ in replies:
        assert code in (200, 400, 404, 415)
        assert headers["x-frame-options"] == "DENY"
        assert "frame-ancestors 'none'" in headers["content-security-policy"]
        assert headers["x-content-type-options"] == "nosniff"


def test_refusals_quote_only_a_prefix_of_what_they_refuse(console):
    graph, server = console
    port = server.server_address[1]
    long_id = "x" * 60000
    for action, body in (("move", {"block": long_id, "place": "p0"}),
                         ("judge", {"execution_id": long_id, "correct": True}),
                         ("answer", {"question_id": "q", "answer": [long_id[:20]] * 2000}),
                         ("judge", {"execution_id": "e", "correct": True, "comment": long_id})):
        code, _, reply = post(server, action, json.dumps(body).encode())
        assert code == 400 and len(reply) < 1000, (action, len(reply))
    code, _, reply = post(server, "move", json.dumps({"block": long_id}).encode())
    assert "x" * 64 in error_of(reply) and "60000 characters" in error_of(reply)
    code, _, reply = parse(exchange(server, f"GET /{long_id[:8000]} HTTP/1.1\r\n"
                                            f"Host: 127.0.0.1:{port}\r\n\r\n"))
    assert code == 404 and len(reply) < 1000
    code, _, reply = parse(exchange(server, f"GET / HTTP/1.1\r\nHost: {long_id[:8000]}\r\n\r\n"))
    assert code == 403 and len(reply) < 1000
    assert graph.calls == []


def read_event(sock: socket.socket, marker: bytes = b"") -> bytes:
    """Read an event stream up to an ``event: state`` containing ``marker``."""
    data = b""
    while True:
        events = data.split(b"\n\n")
        if any(b"event: state\ndata: " in e and marker in e for e in events[:-1]):
            return data
        chunk = sock.recv(1 << 16)   # the socket's timeout bounds the wait
        if not chunk:
            return data
        data += chunk


def test_event_streams_are_bounded_and_leave_requests_answered(console):
    graph, server = console
    threads = threading.active_count()
    streams, refusal = [], b""
    try:
        for _ in range(64):   # open streams until one is refused
            sock = connect(server)
            sock.sendall(b"GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            first = read_event(sock)
            if parse(first)[0] != 200:
                refusal = first
                sock.close()
                break
            assert b"\nevent: state\ndata: {" in first
            streams.append(sock)
        code, _, reply = parse(refusal)   # past the bound: a refusal, with a sentence
        assert code == 503 and "too many event streams" in error_of(reply)
        assert len(streams) == server.stream_count == console_server.MAX_EVENT_STREAMS
        assert threading.active_count() - threads <= MORE_THREADS
        # the page's requests are still answered, and every stream sees the change
        code, _, reply = post(server, "new_scene", b"{}")
        assert code == 200 and json.loads(reply)["ok"] is True
        for sock in streams:
            assert b'"scene-seed3"' in read_event(sock, b'"scene-seed3"')
    finally:
        for sock in streams:
            sock.close()
    deadline = time.monotonic() + WAIT_S   # closed streams free their places
    while server.stream_count and time.monotonic() < deadline:
        time.sleep(0.05)
    assert server.stream_count == 0


def answered(socks: list, count: int) -> dict:
    """Wait (at most WAIT_S) until ``count`` of ``socks`` have a whole reply: {socket: reply}."""
    data, done = {sock: b"" for sock in socks}, {}
    deadline = time.monotonic() + WAIT_S
    while len(done) < count and time.monotonic() < deadline:
        readable, _, _ = select.select([s for s in socks if s not in done], [], [], 0.2)
        for sock in readable:
            try:
                chunk = sock.recv(1 << 16)
            except ConnectionResetError:
                chunk = b""
            data[sock] += chunk
            if not chunk:
                done[sock] = data[sock]
    return done


def test_actions_waiting_for_the_graph_are_bounded(console):
    """While the graph does not answer, POSTs queue up to a bound; past it, 503 at once."""
    graph, server = console
    release, reset = threading.Event(), graph.reset
    graph.reset = lambda *args, **kwargs: (release.wait(WAIT_S), reset(*args, **kwargs))[1]
    bound = console_server.MAX_QUEUED_ACTIONS
    socks = [connect(server) for _ in range(bound + 4)]
    try:
        for sock in socks:
            sock.sendall(post_head(server, "new_scene", 2).encode() + b"{}")
        refused = answered(socks, 4)   # the graph answers nothing yet: these are refusals
        assert len(refused) == 4
        for reply in refused.values():
            code, _, body = parse(reply)
            assert code == 503 and "the console is busy" in error_of(body)
        code, _, body = get(server, "/api/state")   # reads are not queued behind them
        assert code == 200 and json.loads(body)["scene"] is None
        release.set()   # the graph answers: every queued action is done
        waited = answered([sock for sock in socks if sock not in refused], bound)
        assert [parse(reply)[0] for reply in waited.values()] == [200] * bound
    finally:
        release.set()
        for sock in socks:
            sock.close()


def test_other_methods_are_refused(console):
    graph, server = console
    for method in ("PUT", "DELETE", "OPTIONS"):
        code, headers, _ = parse(exchange(server, f"{method} /api/move HTTP/1.1\r\n"
                                                  f"Host: 127.0.0.1\r\nContent-Length: 0\r\n\r\n"))
        assert code == 405 and headers["allow"] == "GET, POST"
    assert graph.calls == []
