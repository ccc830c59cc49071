"""
Probe the console's HTTP server with hostile clients and measure it (not a test: numbers).

The server runs in a process of its own over the fake graph of test_console_requests.py
(its threads and RSS read from /proc), the clients in this one, over raw sockets. Each
probe starts a fresh server; ``streams`` and ``combined`` first put ten executions with
1 MB ids each into the session (10 MB of snapshot, as the graph could). The probes:

    negative_cl   POST with Content-Length: -1 and a 20 MB id: reply size, body taken
    held          20 connections with Content-Length: -1 held open: answered within 5 s
    half_open     300 connections that send nothing: threads, then a GET /api/state
    deep          a 60 KB body nested 30,000 deep: answered or not
    headers       a foreign Origin, application/jsonx, the framing headers of GET /
    streams       50 event streams: first events (within 30 s), 503s, peak RSS/threads
    combined      300 half-open connections, then the 50 event streams
    idle          100 connections that send nothing, 50 half a request head, 50 a head
                  and 10 of 100 body bytes: how many the server still holds open
                  5 s past its read deadlines (HEAD_TIMEOUT_S, BODY_TIMEOUT_S)

``--variant bounded`` runs the server as a ThreadingHTTPServer subclass with a 16-thread
pool and a 10 s read timeout (only for the server before the asyncio one). Run from the
repository top, in a shell of scripts/env.sh (about two minutes):

    python tests/console/probe_console_http.py [--variant bounded] [PROBE ...]
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
import selectors
import socket
import subprocess
import sys
import time

HERE = Path(__file__).resolve().parent
PROBES = ("negative_cl", "held", "half_open", "deep", "headers", "streams", "combined", "idle")


def serve(big: bool, variant: str) -> None:
    """Run a console server (in the child process); print its port."""
    sys.path.insert(0, str(HERE))
    from test_console_requests import FakeGraph

    from pbd_sim.console import server as console_server
    from pbd_sim.console.images import ImageStore
    from pbd_sim.console.teaching_session import TeachingSession

    session = TeachingSession(FakeGraph(), seed=3)
    server_class = console_server.ConsoleServer
    if variant == "bounded":
        from concurrent.futures import ThreadPoolExecutor

        class Bounded(console_server.ConsoleServer):
            pool = ThreadPoolExecutor(16)

            def process_request(self, request, client_address):
                self.pool.submit(self.process_request_thread, request, client_address)

        console_server._Handler.timeout = 10
        server_class = Bounded
    server = server_class(session, ImageStore(), port=0)
    for i in range(10 if big else 0):
        session.on_execution({"execution_id": f"e{i}" + "x" * 1_000_000, "scene_id": "s",
                              "model_revision": 1, "success": True, "message": "",
                              "placements": []})
    print(server.server_address[1], flush=True)
    server.serve_forever()


def status(pid: int) -> dict:
    """Threads and RSS (MB) of process ``pid``."""
    fields = dict(line.split(":", 1) for line in Path(f"/proc/{pid}/status").read_text()
                  .splitlines() if ":" in line)
    return {"threads": int(fields["Threads"]), "rss_mb": int(fields["VmRSS"].split()[0]) // 1024}


def connect(port: int, timeout: float = 30.0) -> socket.socket:
    return socket.create_connection(("127.0.0.1", port), timeout=timeout)


def receive(sock: socket.socket, limit_s: float) -> bytes:
    """Everything until the server closes, or what came within ``limit_s`` (the tests')."""
    sys.path.insert(0, str(HERE))
    from test_console_http_hardening import receive as received

    return received(sock, limit_s)


def post_head(path: str, length, content_type: str = "application/json",
              extra: str = "") -> bytes:
    return (f"POST {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: {content_type}\r\n"
            f"Content-Length: {length}\r\n{extra}\r\n").encode()


def state_latency(port: int, limit_s: float = 30.0) -> float | None:
    """Seconds until GET /api/state is answered (None: not within ``limit_s``)."""
    start = time.monotonic()
    with connect(port, limit_s) as sock:
        sock.sendall(b"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        reply = receive(sock, limit_s)
    return round(time.monotonic() - start, 3) if reply.startswith(b"HTTP/1.") else None


def probe_negative_cl(port: int, pid: int) -> dict:
    data = post_head("/api/judge", -1) + json.dumps(
        {"execution_id": "A" * (20 << 20), "correct": True}).encode()
    sent = 0
    with connect(port) as sock:
        try:
            while sent < len(data):
                sent += sock.send(data[sent:sent + 65536])
            sock.shutdown(socket.SHUT_WR)
        except OSError:
            pass   # refused before the body was read: the server closed
        reply = receive(sock, 30.0)
    return {"status": reply[:12].decode(), "reply_bytes": len(reply), "bytes_taken": sent}


def probe_held(port: int, pid: int) -> dict:
    socks = [connect(port) for _ in range(20)]
    for sock in socks:
        sock.sendall(post_head("/api/move", -1) + b'{"block": "b0", "place": "p0"}')
    time.sleep(5.0)
    threads = status(pid)["threads"]
    answered = 0
    for sock in socks:
        sock.setblocking(False)
        try:
            answered += sock.recv(16).startswith(b"HTTP/1.")
        except OSError:
            pass
        sock.close()
    return {"answered_within_5s": answered, "of": len(socks), "threads": threads}


def probe_half_open(port: int, pid: int) -> dict:
    socks = [connect(port) for _ in range(300)]
    time.sleep(2.0)
    result = {**status(pid), "state_latency_s": state_latency(port)}
    for sock in socks:
        sock.close()
    return result


def probe_idle(port: int, pid: int) -> dict:
    sys.path.insert(0, str(HERE.parents[1] / "ros2_ws" / "src" / "pbd_sim"))
    from pbd_sim.console.server import BODY_TIMEOUT_S, HEAD_TIMEOUT_S

    kinds = {"nothing": (100, b""), "half_head": (50, b"GET /api/state HTTP/1.1\r\nHo"),
             "short_body": (50, post_head("/api/move", 100) + b'{"block": ')}
    socks = {kind: [] for kind in kinds}
    for kind, (n, data) in kinds.items():
        for _ in range(n):
            sock = connect(port)
            if data:
                sock.sendall(data)
            sock.setblocking(False)
            socks[kind].append(sock)
    start, wait = time.monotonic(), HEAD_TIMEOUT_S + BODY_TIMEOUT_S + 5.0
    answered: set[int] = set()      # ids of the sockets the server replied on or closed
    while time.monotonic() - start < wait and len(answered) < sum(map(len, socks.values())):
        for sock in (s for group in socks.values() for s in group if id(s) not in answered):
            try:
                sock.recv(65536)     # a reply (408) or b"" (closed): either ends the wait
                answered.add(id(sock))
            except BlockingIOError:
                pass                 # still held open, without a word
            except OSError:
                answered.add(id(sock))
        time.sleep(0.2)
    result = {"waited_s": round(time.monotonic() - start, 1), **status(pid)}
    for kind, group in socks.items():
        left = sum(id(sock) not in answered for sock in group)
        result[kind] = {"of": len(group), "left_waiting": left}
        for sock in group:
            sock.close()
    result["state_latency_s"] = state_latency(port)
    return result


def probe_deep(port: int, pid: int) -> dict:
    body = b"[" * 30000 + b"]" * 30000
    with connect(port) as sock:
        sock.sendall(post_head("/api/move", len(body)) + body)
        reply = receive(sock, 10.0)
    return {"status": reply[:12].decode() or None, "reply_bytes": len(reply)}


def probe_headers(port: int, pid: int) -> dict:
    result = {}
    for name, content_type, extra in (
            ("foreign_origin", "application/json", "Origin: http://evil.example\r\n"),
            ("jsonx", "application/jsonx", "")):
        with connect(port) as sock:
            sock.sendall(post_head("/api/new_scene", 2, content_type, extra) + b"{}")
            result[name] = receive(sock, 10.0)[:12].decode()
    with connect(port) as sock:
        sock.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        head = receive(sock, 10.0).split(b"\r\n\r\n")[0].decode("latin-1")
    result["framing_headers"] = [line for line in head.split("\r\n") if line.split(":")[0].lower()
                                 in ("x-frame-options", "content-security-policy",
                                     "x-content-type-options")]
    return result


def probe_streams(port: int, pid: int, count: int = 50, limit_s: float = 30.0) -> dict:
    start, selector = time.monotonic(), selectors.DefaultSelector()
    for i in range(count):
        sock = connect(port)
        sock.sendall(b"GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        sock.setblocking(False)
        selector.register(sock, selectors.EVENT_READ, (i, bytearray()))
    first, refused, peak = [], 0, {"threads": 0, "rss_mb": 0}
    while selector.get_map() and time.monotonic() - start < limit_s:
        for key, _ in selector.select(0.2):
            _, data = key.data
            try:
                chunk = key.fileobj.recv(1 << 20)
            except OSError:
                chunk = b""
            data += chunk
            whole = b"event: state" in data[:4096] and data.endswith(b"\n\n")
            if data[9:12] == b"503":
                refused += 1
            elif chunk and not whole:
                continue   # the first event is not whole yet
            elif chunk:
                first.append(time.monotonic() - start)
            selector.unregister(key.fileobj)
            key.fileobj.close()
        now = status(pid)
        peak = {k: max(peak[k], now[k]) for k in peak}
    latency = state_latency(port)
    for key in list(selector.get_map().values()):
        key.fileobj.close()
    first.sort()
    return {"first_event": len(first), "refused_503": refused, "of": count,
            "first_event_median_s": round(first[len(first) // 2], 2) if first else None,
            "first_event_max_s": round(first[-1], 2) if first else None,
            "peak_threads": peak["threads"], "peak_rss_mb": peak["rss_mb"],
            "state_latency_s": latency}


def probe_combined(port: int, pid: int) -> dict:
    half_open = [connect(port) for _ in range(300)]
    try:
        return probe_streams(port, pid)
    finally:
        for sock in half_open:
            sock.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("probes", nargs="*", default=list(PROBES), help=", ".join(PROBES))
    parser.add_argument("--variant", choices=("plain", "bounded"), default="plain")
    parser.add_argument("--serve", choices=("small", "big"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        return serve(args.serve == "big", args.variant)
    unknown = set(args.probes) - set(PROBES)
    if unknown:
        parser.error(f"no probe {', '.join(sorted(unknown))} (probes: {', '.join(PROBES)})")
    for name in args.probes:
        big = "big" if name in ("streams", "combined") else "small"
        child = subprocess.Popen([sys.executable, __file__, "--serve", big, "--variant",
                                  args.variant], stdout=subprocess.PIPE, text=True)
        try:
            port = int(child.stdout.readline())
            time.sleep(0.5)
            result = globals()["probe_" + name](port, child.pid)
        finally:
            child.kill()
            child.wait()
        print(name, json.dumps(result), flush=True)


if __name__ == "__main__":
    main()
