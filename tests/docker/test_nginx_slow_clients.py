"""docker/nginx.conf in front of a real `glint serve`, under slow-client attacks: the proof of
docs/deploy.md, "Slow clients".

Run by ctest: /usr/bin/python3 test_nginx_slow_clients.py --glint PATH/TO/glint --source ROOT

The nginx that runs is the real file, changed only where this machine needs it
(nginx_util.nginx_copy: upstream host 127.0.0.1 and the server's free ports, a free listen port,
pid, logs and temporary folders in a temporary folder, one process in the foreground, so one
worker). Its timeouts are NOT shortened: the attacks meet the shipped client_header_timeout and
client_body_timeout (read from the file, at most 10 s), so the test takes about a minute.

Each attack runs alone, from a loopback address of its own (nginx's limits are per address,
and the normal client, 127.0.0.1, is not the attacker), bounded in count and time:

1. slowloris: 1500 connections, opened within 3 s, send a request line, then one header byte a
   second, never finishing: more than the server's 32 REST threads, and more than nginx's usual
   worker_connections 1024, which this attack exhausts (new clients are then turned away);
2. slow body: 40 POSTs with a 10 MiB Content-Length whose body trickles at a byte a second for
   longer than client_body_timeout, then stops;
3. stalled: 100 connections that send nothing;
4. header flood: a 17 KiB header line, 80 lines of 1000 bytes, 20000 short lines.

While each runs, a normal client on 127.0.0.1 asks GET /api/config and GET
/api/docs/fig7-trefoil (owner token) through nginx every 0.2 s, and every answer is 200 within
REST_BOUND_S; a WebSocket through nginx gets `welcome` after `hello` within WS_BOUND_S. And
nginx cuts the attackers, so that nothing is held forever: slowloris and stalled connections
close client_header_timeout after they connect (that timeout bounds the whole header, however
it trickles); a trickled body lives as long as it keeps trickling (client_body_timeout is the
time between two reads, not a total), but nginx holds at most limit_conn (32) of them per
address, answers the rest 429, and closes a body client_body_timeout after its last byte; the
floods get 400 at once. None of it reaches the server: the access log shows no upstream for any
attacker's request, and the server's REST port never has more than a few connections.

The last test runs the same slowloris straight at `glint serve` (no nginx) and prints what the
normal client gets then, for docs/deploy.md; it asserts nothing about cpp-httplib.
"""
import asyncio
import http.client
import json
import os
import re
import resource
import statistics
import sys
import tempfile
import threading
import time
import unittest

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "server"))
import glint_server_util as U  # noqa: E402
import nginx_util as N  # noqa: E402

import websockets  # noqa: E402

DOC = "fig7-trefoil"
NORMAL = "127.0.0.1"        # the normal client
SLOWLORIS = "127.0.0.2"     # one loopback address per attack
SLOW_BODY = "127.0.0.3"
STALLED = "127.0.0.4"
FLOOD = "127.0.0.5"

SLOWLORIS_CONNS = 1500    # over the server's 32 REST threads, and over nginx's usual 1024
SLOWLORIS_PACE_S = 0.002  # between two connections: all of them open within the header timeout
SLOW_BODY_CONNS = 40
STALLED_CONNS = 100
FLOOD_ROUNDS = 8
TRICKLE_EVERY_S = 1.0

REST_BOUND_S = 2.0      # every normal REST answer under attack, through nginx
WS_BOUND_S = 5.0        # connect + hello -> welcome under attack, through nginx
FLOOD_BOUND_S = 2.0     # a flood request answered 400
CUT_SLACK_S = 5.0       # nginx cuts within its timeout plus this (a loaded 2-core machine)
MAX_GLINT_CONNS = 4     # the server's REST connections at any sample: the normal client's only

RESULTS = []            # one line per phase, printed at the end


def report(line):
    RESULTS.append(line)
    print("\n  " + line, file=sys.stderr, flush=True)


def ms(seconds):
    return "%.0f ms" % (seconds * 1000)


def spread(values):
    """min / median / max of a list of seconds, as text."""
    if not values:
        return "none"
    return "%.2f / %.2f / %.2f s" % (min(values), statistics.median(values), max(values))


def rss_mib(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return 0.0


def established(port):
    """The server side of ESTABLISHED TCP connections to `port` on this machine."""
    count = 0
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            with open(table) as f:
                lines = f.readlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if fields[3] == "01" and int(fields[1].rsplit(":", 1)[1], 16) == port:
                count += 1
    return count


# ---- attackers ------------------------------------------------------------------------------


class Conn:
    """One attacker's connection: when it connected, what it sent, when nginx cut it."""

    def __init__(self):
        self.connected = None
        self.last_sent = None
        self.sent = 0           # trickled bytes
        self.answer = b""
        self.answered = None    # when the first byte of an answer came
        self.closed = None      # when the connection closed (EOF or reset)
        self.reset = False

    @property
    def cut(self):
        """When nginx answered or closed, or None if it never did."""
        times = [t for t in (self.answered, self.closed) if t is not None]
        return min(times) if times else None

    @property
    def status(self):
        m = re.match(rb"HTTP/1\.[01] (\d{3})", self.answer)
        return int(m.group(1)) if m else None

    def outcome(self):
        if self.status is not None:
            return str(self.status)
        return "reset" if self.reset else "closed" if self.closed is not None else "open"


async def _read_until_closed(reader, conn):
    try:
        while True:
            data = await reader.read(65536)
            if not data:
                break
            if conn.answered is None:
                conn.answered = time.monotonic()
            conn.answer += data
    except (ConnectionError, OSError):
        conn.reset = True
    conn.closed = time.monotonic()


async def attacker(addr, port, first=b"", trickle=b"", trickle_for=None, give_up=60.0):
    """Connects from `addr`, sends `first`, then one byte of `trickle` every TRICKLE_EVERY_S
    (for `trickle_for` seconds, if given) until the other side answers or closes, or `give_up`
    seconds pass; returns the Conn. An answer ends the attack at once (as a real one would)."""
    conn = Conn()
    reader, writer = await asyncio.open_connection("127.0.0.1", port, local_addr=(addr, 0))
    conn.connected = time.monotonic()
    read = asyncio.ensure_future(_read_until_closed(reader, conn))
    try:
        if first:
            writer.write(first)
            conn.last_sent = time.monotonic()
        while not read.done() and conn.answered is None:
            left = give_up - (time.monotonic() - conn.connected)
            if left <= 0:
                break
            await asyncio.wait([read], timeout=min(TRICKLE_EVERY_S, left))
            if read.done() or conn.answered is not None:
                break
            trickling = trickle_for is None or time.monotonic() - conn.connected < trickle_for
            if trickling and conn.sent < len(trickle):
                writer.write(trickle[conn.sent:conn.sent + 1])
                conn.sent += 1
                conn.last_sent = time.monotonic()
    except (ConnectionError, OSError):
        conn.reset = True
        conn.closed = conn.closed or time.monotonic()
    finally:
        if not read.done():
            read.cancel()
        writer.transport.abort()
    return conn


async def many(count, *args, pace=0.0, **kw):
    """`count` attackers, one every `pace` seconds, each held as attacker() says."""
    tasks = []
    for i in range(count):
        tasks.append(asyncio.ensure_future(attacker(*args, **kw)))
        if pace:
            await asyncio.sleep(pace)
    return await asyncio.gather(*tasks)


async def one_request(addr, port, data, timeout=10.0):
    """Sends `data` at once from `addr`; returns (status or None, seconds to the answer)."""
    t0 = time.monotonic()
    reader, writer = await asyncio.open_connection("127.0.0.1", port, local_addr=(addr, 0))
    answer = b""
    try:
        writer.write(data)
        try:
            await writer.drain()
        except (ConnectionError, OSError):
            pass  # nginx answered and closed while the rest was still going out
        deadline = t0 + timeout
        while b"\r\n" not in answer and time.monotonic() < deadline:
            chunk = await asyncio.wait_for(reader.read(65536), deadline - time.monotonic())
            if not chunk:
                break
            answer += chunk
    except (ConnectionError, OSError, asyncio.TimeoutError):
        pass
    finally:
        writer.transport.abort()
    m = re.match(rb"HTTP/1\.[01] (\d{3})", answer)
    return (int(m.group(1)) if m else None), time.monotonic() - t0


# ---- the normal client ----------------------------------------------------------------------


class Prober(threading.Thread):
    """A normal client on 127.0.0.1: GET /api/config and GET /api/docs/DOC (owner token),
    alternately, every 0.2 s, each on a fresh connection; after each answer it also counts the
    server's REST connections and notes nginx's memory."""

    def __init__(self, port, token, glint_port, nginx_pid, timeout=10.0):
        super().__init__(daemon=True)
        self.port, self.token, self.glint_port, self.timeout = port, token, glint_port, timeout
        self.nginx_pid = nginx_pid
        self.samples = []   # (path, status or error, seconds)
        self.glint_conns = 0
        self.nginx_mib = 0.0
        self.halt = threading.Event()

    def get(self, path):
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=self.timeout,
                                          source_address=(NORMAL, 0))
        try:
            conn.request("GET", path, headers={"Authorization": "Bearer " + self.token})
            response = conn.getresponse()
            body = response.read()
            if response.status == 200 and path.startswith("/api/docs/"):
                if json.loads(body).get("id") != DOC:
                    return "a document other than %s" % DOC
            return response.status
        finally:
            conn.close()

    def run(self):
        paths = ("/api/config", "/api/docs/" + DOC)
        i = 0
        while not self.halt.is_set():
            path = paths[i % 2]
            i += 1
            t0 = time.monotonic()
            try:
                status = self.get(path)
            except Exception as e:  # a timeout, a reset: the test fails with it
                status = repr(e)
            self.samples.append((path, status, time.monotonic() - t0))
            self.glint_conns = max(self.glint_conns, established(self.glint_port))
            self.nginx_mib = max(self.nginx_mib, rss_mib(self.nginx_pid))
            self.halt.wait(0.2)

    def stop(self):
        self.halt.set()
        self.join(30)


# ---- the test -------------------------------------------------------------------------------


@unittest.skipUnless(N.NGINX, N.NO_NGINX)
class NginxSlowClients(unittest.TestCase):
    """docker/nginx.conf, as shipped, in front of `glint serve`."""

    @classmethod
    def setUpClass(cls):
        # With its nginx.d/ snippets in place, as nginx reads it in the container.
        cls.conf = N.read_conf(os.path.join(U.SOURCE, "docker", "nginx.conf"),
                               os.path.join(U.SOURCE, "docker"))
        cls.tree = N.nginx_parse(cls.conf)
        http_block = N.find(cls.tree, "http")[0][2]

        def value(name):
            found = N.directives(N.server_block(cls.tree), name) or \
                N.directives(http_block, name)
            assert found, "docker/nginx.conf has no %s" % name
            return found[0]
        cls.header_timeout = N.seconds(value("client_header_timeout")[0])
        cls.body_timeout = N.seconds(value("client_body_timeout")[0])
        cls.reset_timedout = value("reset_timedout_connection")
        cls.worker_connections, = [int(a[0]) for a in N.directives(
            N.find(cls.tree, "events")[0][2], "worker_connections")]
        cls.rlimit_nofile, = [int(a[0]) for _, a, _ in N.find(cls.tree, "worker_rlimit_nofile")]
        api = N.find(cls.tree, "location", "/api/")[0][2]
        cls.api_limit_conn, = [int(a[1]) for a in N.directives(api, "limit_conn")]

        # The attackers' sockets, and nginx's (it inherits this limit: one process, no workers).
        soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
        want = 4 * SLOWLORIS_CONNS + 1000
        if soft < want:
            soft = want if hard == resource.RLIM_INFINITY else min(want, hard)
            resource.setrlimit(resource.RLIMIT_NOFILE, (soft, hard))
        if soft < 2 * SLOWLORIS_CONNS + 500:
            raise unittest.SkipTest("open files limited to %d: the attacks need %d" % (soft, want))

        cls.port = U.free_port()
        cls.public = "http://127.0.0.1:%d" % cls.port
        cls.server = U.Server(extra_args=["--origin", cls.public, "--public-ws-url", "/ws"])
        cls.tmp = tempfile.TemporaryDirectory()
        cls.nginx = None
        try:
            cls.server.start()
            cls.docs = cls.server.docs()
            # The upstreams' ports (the image's --port and --ws-port) become the server's.
            upstreams = {}
            for _, args, children in N.find(cls.tree, "upstream"):
                target, = [a[0] for a in N.directives(children, "server")]
                upstreams[args[0]] = target.rsplit(":", 1)
            ports, hosts = {}, set()
            for location, port in ((("/api/",), cls.server.port),
                                   (("=", "/ws"), cls.server.ws_port)):
                children = N.find(cls.tree, "location", *location)[0][2]
                (target,), = N.directives(children, "proxy_pass")
                host, upstream_port = upstreams[target[len("http://"):]]
                ports[int(upstream_port)] = port
                hosts.add(host)
            host, = hosts
            text = N.nginx_copy(cls.conf, cls.tmp.name, host, ports, "127.0.0.1:%d" % cls.port,
                                daemon=True)
            cls.nginx = N.Nginx(text, cls.tmp.name, cls.port)
            cls.nginx.wait_ready()
        except Exception:
            cls.tearDownClass()
            raise

    @classmethod
    def tearDownClass(cls):
        if cls.nginx is not None:
            cls.nginx.stop()
        cls.server.cleanup()
        cls.tmp.cleanup()
        if RESULTS:
            print("\nnginx in front of glint serve, under attack:\n  " + "\n  ".join(RESULTS),
                  file=sys.stderr, flush=True)

    def setUp(self):
        self.assertTrue(self.server.alive(), self.server.log_tail())

    # ---- one attack, with the normal client beside it ----------------------------------------

    async def hello(self):
        """A WebSocket through nginx: connect, hello, welcome; returns the seconds it took, or
        what went wrong."""
        try:
            return await self._hello()
        except Exception as e:
            return "%s: %s" % (type(e).__name__, e)

    async def _hello(self):
        entry = self.docs[DOC]
        t0 = time.monotonic()
        ws = await websockets.connect("ws://127.0.0.1:%d/ws" % self.port, origin=self.public,
                                      ping_interval=None, compression=None,
                                      max_size=64 * U.MiB, open_timeout=WS_BOUND_S * 4,
                                      close_timeout=5)
        client = U.WsClient(ws, "normal")
        try:
            await client.send({"type": "hello", "protocol": 1, "doc": DOC,
                               "token": entry["edit_token"], "name": "normal"})
            msg = await client.wait_type(("welcome", "error"), timeout=WS_BOUND_S * 4)
            if msg["type"] != "welcome":
                return "hello got " + U.short(U.strip(msg))
            return time.monotonic() - t0
        finally:
            await client.close()

    async def hellos(self, attack, first_after=1.5, every=3.0):
        """WebSocket hellos while the attack runs: the first after `first_after` seconds (the
        attackers connected by then), then every `every` seconds until it ends."""
        await asyncio.wait([attack], timeout=first_after)
        times = [await self.hello()]
        while not attack.done():
            await asyncio.wait([attack], timeout=every)
            if not attack.done():
                times.append(await self.hello())
        return times

    def run_attack(self, name, attack, limit=180):
        """Runs `attack` (a coroutine function) with the prober and WebSocket hellos beside it;
        asserts what the normal client got and returns the attack's result."""
        prober = Prober(self.port, self.server.owner_token, self.server.port,
                        self.nginx.proc.pid)
        prober.start()

        async def go():
            task = asyncio.ensure_future(attack())
            ws_times = await self.hellos(task)
            return await task, ws_times
        try:
            result, ws_times = U.run_async(go(), timeout=limit)
        finally:
            prober.stop()
        bad = [s for s in prober.samples if s[1] != 200]
        slow = [s for s in prober.samples if s[2] > REST_BOUND_S]
        rest = [s[2] for s in prober.samples]
        report("%s: REST through nginx %d answers, %s (min / median / max), %d not 200, %d over "
               "%.0f s; WebSocket hello -> welcome %s; the server's REST connections at most "
               "%d; nginx's memory at most %.0f MiB"
               % (name, len(rest), spread(rest), len(bad), len(slow), REST_BOUND_S,
                  " / ".join(ms(t) if isinstance(t, float) else t for t in ws_times),
                  prober.glint_conns, prober.nginx_mib))
        self.assertGreaterEqual(len(prober.samples), 4, "the normal client hardly ran")
        self.assertEqual(bad, [], "%s: the normal client got errors" % name)
        self.assertEqual(slow, [], "%s: REST answers slower than %.0f s" % (name, REST_BOUND_S))
        for t in ws_times:
            self.assertIsInstance(t, float, "%s: a WebSocket through nginx failed" % name)
            self.assertLess(t, WS_BOUND_S, "%s: hello -> welcome took %.1f s" % (name, t))
        self.assertLessEqual(prober.glint_conns, MAX_GLINT_CONNS,
                             "%s: the attack reached the server's REST port" % name)
        self.assertTrue(self.server.alive(), self.server.log_tail())
        self.assertNotIn("worker_connections are not enough", self.nginx.log("error.log"))
        return result

    def log_lines(self, addr, expect=0, wait=5.0):
        """Access log lines of requests from `addr`, once there are at least `expect` (nginx
        logs a request when it ends)."""
        deadline = time.monotonic() + wait
        while True:
            lines = [line for line in self.nginx.log().splitlines()
                     if line.startswith(addr + " ")]
            if len(lines) >= expect or time.monotonic() > deadline:
                return lines

    def assertNeverProxied(self, addr, expect=0, statuses=()):
        """No request from `addr` went upstream; each one ended with one of `statuses`."""
        lines = self.log_lines(addr, expect)
        self.assertGreaterEqual(len(lines), expect, "\n".join(lines[-5:]))
        for line in lines:
            m = re.search(r'" (\d{3}) \d+ [\d.]+ upstream=(\S+)', line)
            self.assertTrue(m, line)
            self.assertEqual(m.group(2), "-/-/-", "went to the server: " + line)
            self.assertIn(int(m.group(1)), statuses, line)

    def assertCut(self, name, conns, timeout, since="connected"):
        """Every connection was answered or closed `timeout` seconds (nginx's) after its
        `since` time, give or take CUT_SLACK_S late or 1 s early; returns those times."""
        open_ = [c for c in conns if c.cut is None]
        self.assertEqual(open_, [], "%s: %d connections still open when the attacker gave up"
                         % (name, len(open_)))
        held = [c.cut - getattr(c, since) for c in conns]
        early = [t for t in held if t < timeout - 1.0]
        late = [t for t in held if t > timeout + CUT_SLACK_S]
        self.assertEqual((early, late), ([], []), "%s: nginx's %d s timeout cut at %s"
                         % (name, timeout, spread(held)))
        return held

    # ---- the real file's values ------------------------------------------------------------

    def test_0_shipped_timeouts(self):
        # The attacks below meet these very values (not shortened in the running copy).
        self.assertLessEqual(self.header_timeout, 10)
        self.assertLessEqual(self.body_timeout, 10)
        self.assertEqual(self.reset_timedout, ["on"])
        self.assertLess(self.api_limit_conn, SLOW_BODY_CONNS)
        # Room for the slowloris below (more than nginx's usual 1024, which it would exhaust),
        # and two descriptors for each connection.
        self.assertGreater(self.worker_connections, SLOWLORIS_CONNS)
        self.assertGreater(SLOWLORIS_CONNS, 1024)
        self.assertGreaterEqual(self.rlimit_nofile, 2 * self.worker_connections)
        with open(self.nginx.path) as f:
            copy = f.read()
        self.assertIn("client_header_timeout %ds;" % self.header_timeout, copy)
        self.assertIn("client_body_timeout %ds;" % self.body_timeout, copy)

    # ---- the attacks -----------------------------------------------------------------------

    def test_1_slowloris(self):
        first = b"GET /api/config HTTP/1.1\r\nHost: 127.0.0.1\r\n"
        trickle = b"X-Slow: " + b"a" * 1000  # never ends: no CRLF
        give_up = self.header_timeout + CUT_SLACK_S + 10
        conns = self.run_attack("slowloris (%d connections, a header byte a second)"
                                % SLOWLORIS_CONNS, lambda: many(
                                    SLOWLORIS_CONNS, SLOWLORIS, self.port, first, trickle,
                                    pace=SLOWLORIS_PACE_S, give_up=give_up))
        held = self.assertCut("slowloris", conns, self.header_timeout)
        report("slowloris: nginx cut all %d after %s (client_header_timeout %d s), each having "
               "trickled %s bytes; they got: %s"
               % (len(conns), spread(held), self.header_timeout,
                  "%d-%d" % (min(c.sent for c in conns), max(c.sent for c in conns)),
                  sorted(set(c.outcome() for c in conns))))
        # They really trickled: the timeout bounds the whole header, not the time between bytes.
        self.assertGreaterEqual(min(c.sent for c in conns), self.header_timeout // 2)
        self.assertNeverProxied(SLOWLORIS, SLOWLORIS_CONNS, (408,))

    def test_2_slow_body(self):
        length = 10 * U.MiB
        first = (b"POST /api/docs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json"
                 b"\r\nContent-Length: %d\r\n\r\n" % length)
        trickle = b'{"name": "' + b"a" * 1000
        trickle_for = self.body_timeout + 4   # longer than the timeout: it is between reads
        give_up = trickle_for + self.body_timeout + CUT_SLACK_S + 10
        conns = self.run_attack("slow body (%d POSTs of %d MiB, a byte a second for %d s)"
                                % (SLOW_BODY_CONNS, length // U.MiB, trickle_for), lambda: many(
                                    SLOW_BODY_CONNS, SLOW_BODY, self.port, first, trickle,
                                    trickle_for=trickle_for, give_up=give_up))
        refused = [c for c in conns if c.status == 429]
        held = [c for c in conns if c.status != 429]
        # At most limit_conn bodies per address; the others are refused before their body.
        self.assertLessEqual(len(held), self.api_limit_conn)
        self.assertGreater(len(held), 0)
        refused_after = [c.answered - c.connected for c in refused]
        self.assertTrue(all(t < FLOOD_BOUND_S for t in refused_after), spread(refused_after))
        # A body that trickles outlives client_body_timeout ...
        lived = [c.cut - c.connected for c in held if c.cut is not None]
        self.assertTrue(all(t > trickle_for - 1 for t in lived), spread(lived))
        # ... and is cut client_body_timeout after its last byte.
        after_last = self.assertCut("slow body", held, self.body_timeout, since="last_sent")
        report("slow body: nginx held %d (limit_conn %d per address) and refused %d with 429 "
               "after %s; the held ones lived %s while trickling, then nginx cut them %s after "
               "their last byte (client_body_timeout %d s); they got: %s"
               % (len(held), self.api_limit_conn, len(refused), spread(refused_after),
                  spread(lived), spread(after_last), self.body_timeout,
                  sorted(set(c.outcome() for c in held))))
        self.assertNeverProxied(SLOW_BODY, SLOW_BODY_CONNS, (408, 429))

    def test_3_stalled(self):
        give_up = self.header_timeout + CUT_SLACK_S + 10
        conns = self.run_attack("stalled (%d connections that send nothing)" % STALLED_CONNS,
                                lambda: many(STALLED_CONNS, STALLED, self.port, give_up=give_up))
        held = self.assertCut("stalled", conns, self.header_timeout)
        report("stalled: nginx closed all %d after %s (client_header_timeout %d s); they got: %s"
               % (len(conns), spread(held), self.header_timeout,
                  sorted(set(c.outcome() for c in conns))))
        self.assertNeverProxied(STALLED)  # no request, so no log line either

    def test_4_header_flood(self):
        head = b"GET /api/config HTTP/1.1\r\nHost: 127.0.0.1\r\n"
        shapes = {
            "one 17 KiB line": head + b"X-Big: " + b"a" * (17 * 1024) + b"\r\n\r\n",
            "80 lines of 1000 bytes": head + b"".join(
                b"X-H%d: %s\r\n" % (i, b"b" * 1000) for i in range(80)) + b"\r\n",
            "20000 short lines": head + b"".join(
                b"X-%d: c\r\n" % i for i in range(20000)) + b"\r\n",
        }

        async def flood():
            out = {name: [] for name in shapes}
            for _ in range(FLOOD_ROUNDS):
                for name, data in shapes.items():
                    out[name].append(await one_request(FLOOD, self.port, data))
                await asyncio.sleep(0.2)
            return out
        results = self.run_attack("header flood (%d rounds of 3 shapes)" % FLOOD_ROUNDS, flood)
        for name, answers in results.items():
            statuses = [status for status, _ in answers]
            took = [t for _, t in answers]
            report("header flood, %s (%d KiB): %s, answered after %s"
                   % (name, len(shapes[name]) // 1024, sorted(set(statuses)), spread(took)))
            self.assertEqual(set(statuses), {400}, name)
            self.assertLess(max(took), FLOOD_BOUND_S, name)
        self.assertNeverProxied(FLOOD, FLOOD_ROUNDS * len(shapes), (400,))

    # ---- what nginx buys: the same slowloris straight at the server --------------------------

    def test_5_glint_alone(self):
        """Not asserted: printed for docs/deploy.md."""
        first = b"GET /api/config HTTP/1.1\r\nHost: 127.0.0.1\r\n"
        trickle = b"X-Slow: " + b"a" * 1000
        attack_s = self.header_timeout + 2   # about as long as nginx would hold them
        probes = []

        def probe():
            t0 = time.monotonic()
            try:
                status, _, _ = self.server.request("GET", "/api/config", timeout=3)
            except Exception as e:  # a timeout, most likely
                status = type(e).__name__
            probes.append((status, time.monotonic() - t0))

        async def go():
            loop = asyncio.get_running_loop()
            t0 = time.monotonic()
            attack = asyncio.ensure_future(many(
                SLOWLORIS_CONNS, SLOWLORIS, self.server.port, first, trickle,
                pace=SLOWLORIS_PACE_S, give_up=attack_s))
            await asyncio.sleep(SLOWLORIS_CONNS * SLOWLORIS_PACE_S + 0.5)
            held = established(self.server.port)
            while time.monotonic() - t0 < attack_s - 3.5:  # each probe inside the attack
                await loop.run_in_executor(None, probe)
            conns = await attack
            left = time.monotonic()
            again = None
            for _ in range(20):
                try:
                    status, _, _ = await loop.run_in_executor(
                        None, lambda: self.server.request("GET", "/api/config", timeout=3))
                    if status == 200:
                        again = time.monotonic() - left
                        break
                except Exception:
                    pass
            return conns, held, again
        conns, held, again = U.run_async(go(), timeout=120)
        cut = [c for c in conns if c.cut is not None]
        report("glint alone (no nginx), the same slowloris for %d s: the server had %d of them "
               "open; GET /api/config straight to it: %s; %d attackers cut by the server; it "
               "answered again %s after they left"
               % (attack_s, held, ", ".join("%s after %s" % (s, ms(t)) for s, t in probes),
                  len(cut), "never" if again is None else ms(again)))


if __name__ == "__main__":
    U.main()
