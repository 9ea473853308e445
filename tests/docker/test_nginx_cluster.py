"""docker/cluster/: the nginx in front of three nodes, and the compose file that runs them.

Run by ctest: /usr/bin/python3 test_nginx_cluster.py --source REPO_ROOT [unittest args]

* ClusterFiles (no nginx needed; PyYAML for compose.yaml): compose.yaml runs postgres:15 (a
  volume, a healthcheck), node-1..3 built from docker/Dockerfile with `glint serve` flags that
  docs/deploy.md's flag table documents, node ids and advertised URLs that nginx.conf's
  /nodes/ map knows, ports that the gateways use, and nginx with nginx.conf and nginx.d/ mounted,
  the only published port. nginx.conf keeps docker/nginx.conf's hardening (the same nginx.d/
  snippets), hashes on the document, retries a dead node's requests but never a POST, and its
  gateways listen on loopback only.
* ClusterSyntax: `nginx -t` on a copy whose node names are 127.0.0.1 and whose pid, logs and
  temporary folders are in a temporary folder; once with the snippets inlined (the copy the
  other tests run), once with `include nginx.d/...;` as written and docker/nginx.d beside it.
* ClusterRouting: that copy, its ports (front, gateways, nodes) made free loopback ports, in
  front of three fake nodes (each a REST server and a WebSocket server answering a real
  upgrade, both saying which node they are): for 50 random document ids, /ws/{id} (an upgrade),
  /api/docs/{id} and /api/docs/{id}/render reach the same node, and the ids spread over all
  three; /nodes/node-2/... reaches node 2, its prefix taken off; /api/docs (no id) reaches more
  than one node; when node 2 dies, its ids move (WebSocket and REST of one id to the same other
  node) and no other id moves; a POST whose node is dead is answered 502 `unavailable` and not
  sent to another node, and the next one reaches the next node; a 2 MiB body passes both hops;
  the client's address and Host reach the node through the gateway.
* ClusterDns: the gateways resolve node names when a request comes (compose's DNS), here from
  a fake DNS server; when node-2's name stops resolving (compose removed the container), its
  ids go to the next node (WebSocket and REST alike) and the others stay.

Without nginx the running parts skip, saying so (as test_docker_files.py does); without PyYAML
the compose checks skip.
"""
import base64
import hashlib
import http.client
import http.server
import json
import os
import random
import re
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from nginx_util import (NGINX, NO_NGINX, Nginx, directives, find, main_with_source,  # noqa: E402
                        nginx_local, nginx_parse, read_conf, seconds)

try:
    import yaml
except ImportError:  # Debian: python3-yaml
    yaml = None
NO_YAML = "PyYAML is not installed (apt-get install python3-yaml): compose.yaml not parsed"

SOURCE = None
NODES = ("node-1", "node-2", "node-3")
IDS = 50
SEED = 14   # the random document ids are the same on every run


def read(rel):
    with open(os.path.join(SOURCE, rel)) as f:
        return f.read()


def cluster_conf():
    """docker/cluster/nginx.conf with its nginx.d/ snippets in place."""
    return read_conf(os.path.join(SOURCE, "docker", "cluster", "nginx.conf"),
                     os.path.join(SOURCE, "docker"))


def servers(tree):
    """The http block's `server { ... }` blocks (not an upstream's `server host:port;`)."""
    http_block = find(tree, "http")[0][2]
    return [children for d, _, children in http_block if d == "server" and children is not None]


def listen_of(children):
    (listen,), = [a[:1] for a in directives(children, "listen")]
    return listen


def front_server(tree):
    """The one server that listens beyond loopback."""
    (front,) = [c for c in servers(tree) if not listen_of(c).startswith("127.0.0.1:")]
    return front


def gateways(tree):
    """{gateway address: {"$glint_rest": HOST:PORT, "$glint_ws": HOST:PORT}}"""
    out = {}
    for children in servers(tree):
        if listen_of(children).startswith("127.0.0.1:"):
            out[listen_of(children)] = {a[0]: a[1] for a in directives(children, "set")}
    return out


def map_block(tree, source, target):
    (entries,) = [c for _, a, c in find(tree, "map") if a == [source, target]]
    return {d: a[0] for d, a, _ in entries}


def deploy_flags():
    """The flags of docs/deploy.md's flag table (its rows' first cells)."""
    deploy = read("docs/deploy.md")
    table = deploy[deploy.index("\n## Flags"):]
    return set(re.findall(r"(?m)^\| `(--[\w-]+)", table))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def random_ids(n=IDS, seed=SEED):
    rng = random.Random(seed)
    alphabet = "abcdefghijklmnopqrstuvwxyz0123456789-"
    return ["d" + "".join(rng.choice(alphabet) for _ in range(rng.randint(6, 20)))
            for _ in range(n)]


def run_nginx_t(text, tmp):
    path = os.path.join(tmp, "nginx.conf")
    with open(path, "w") as f:
        f.write(text)
    return subprocess.run([NGINX, "-t", "-p", tmp, "-e", os.path.join(tmp, "startup.log"),
                           "-c", path], capture_output=True, text=True, timeout=60)


# ---- the files ------------------------------------------------------------------------------


class ClusterFiles(unittest.TestCase):
    """docker/cluster/nginx.conf and compose.yaml, read."""

    @classmethod
    def setUpClass(cls):
        cls.text = read("docker/cluster/nginx.conf")
        cls.tree = nginx_parse(cluster_conf())
        cls.single = nginx_parse(read_conf(os.path.join(SOURCE, "docker", "nginx.conf"),
                                           os.path.join(SOURCE, "docker")))

    def front_location(self, *args):
        found = find(front_server(self.tree), "location", *args)
        self.assertEqual(len(found), 1, args)
        return found[0][2]

    # ---- nginx.conf --------------------------------------------------------------------

    def test_one_ring_for_both_protocols(self):
        (upstream,) = [c for _, a, c in find(self.tree, "upstream") if a == ["glint_nodes"]]
        self.assertEqual(directives(upstream, "hash"), [["$glint_doc", "consistent"]])
        members = [a for a in directives(upstream, "server")]
        self.assertEqual(len(members), len(NODES))
        for args in members:
            self.assertIn("max_fails=1", args)
            self.assertIn("fail_timeout=5s", args)
        # Its servers are the gateways, and every front location that proxies to nodes uses
        # it: /ws/ and /api/ hash on the same ring.
        self.assertEqual(sorted(a[0] for a in members), sorted(gateways(self.tree)))
        self.assertEqual(len(find(self.tree, "upstream")), 1)
        for args in (("/ws/",), ("=", "/ws"), ("/api/",), ("/",)):
            self.assertEqual(directives(self.front_location(*args), "proxy_pass"),
                             [["http://glint_nodes"]], args)
        # The reason, written where the next reader looks.
        self.assertIn("ngx_http_upstream_init_chash", self.text)
        self.assertRegex(self.text, r"host\s+AND\s+(#\s*)?port")

    def test_the_key_is_the_document(self):
        entries = map_block(self.tree, "$uri", "$glint_doc")
        self.assertEqual(entries, {"default": "", "~^/ws/([^/?]+)": "$1",
                                   "~^/api/docs/([^/?]+)": "$1"})
        for path, doc in (("/ws/fig7-trefoil", "fig7-trefoil"), ("/api/docs/a-b", "a-b"),
                          ("/api/docs/a-b/render", "a-b"), ("/api/docs/x/layers/0/color", "x"),
                          ("/api/docs", ""), ("/api/docs/", ""), ("/api/config", ""),
                          ("/ws", ""), ("/index.html", "")):
            found = [re.match(k[1:], path).group(1) for k in entries
                     if k.startswith("~") and re.match(k[1:], path)]
            self.assertEqual(found[:1] or [""], [doc], path)

    def test_gateways_split_each_node_s_two_ports(self):
        found = gateways(self.tree)
        self.assertEqual(len(found), len(NODES))
        hosts = set()
        for address, sets in sorted(found.items()):
            self.assertTrue(address.startswith("127.0.0.1:"), address)   # loopback only
            rest_host, rest_port = sets["$glint_rest"].rsplit(":", 1)
            ws_host, ws_port = sets["$glint_ws"].rsplit(":", 1)
            self.assertEqual(rest_host, ws_host)
            self.assertEqual((rest_port, ws_port), ("8080", "8081"))
            hosts.add(rest_host)
        self.assertEqual(hosts, set(NODES))
        # Each gateway's server: /ws/ and /ws to the WebSocket (upgraded), the rest to REST.
        for children in servers(self.tree):
            if listen_of(children) not in found:
                continue
            locs = {tuple(a): c for d, a, c in children if d == "location"}
            for key in (("/ws/",), ("=", "/ws")):
                ws = locs[key]
                self.assertEqual(directives(ws, "proxy_pass"), [["http://$glint_ws"]])
                headers = {a[0].lower(): a[1] for a in directives(ws, "proxy_set_header")}
                self.assertEqual(headers.get("upgrade"), "$http_upgrade")
                self.assertEqual(headers.get("connection"), "$connection_upgrade")
                self.assertEqual(headers.get("host"), "$http_host")
                self.assertGreaterEqual(seconds(directives(ws, "proxy_read_timeout")[0][0]), 3600)
            self.assertEqual(directives(locs[("/",)], "proxy_pass"), [["http://$glint_rest"]])
            # Under the front's REST timeout: the gateway answers 504 first (not retried).
            front_api = seconds(directives(self.front_location("/api/"),
                                           "proxy_read_timeout")[0][0])
            self.assertLess(seconds(directives(locs[("/",)], "proxy_read_timeout")[0][0]),
                            front_api)
            self.assertEqual(directives(children, "access_log"), [["off"]])

    def test_advertised_urls_map_to_gateways(self):
        gateway_of = map_block(self.tree, "$glint_node", "$glint_gateway")
        self.assertEqual(gateway_of.pop("default"), "")
        found = gateways(self.tree)
        for node, address in gateway_of.items():
            self.assertEqual(found[address]["$glint_rest"].rsplit(":", 1)[0], node)
        self.assertEqual(set(gateway_of), set(NODES))

    def test_retries(self):
        front = front_server(self.tree)
        self.assertEqual(directives(front, "proxy_next_upstream"),
                         [["error", "timeout", "http_502", "http_503"]])
        # No POST is ever sent to a second node (the conf's comment says why).
        for _, args, _ in find(self.tree, "proxy_next_upstream"):
            self.assertNotIn("non_idempotent", args)
        self.assertIn("non_idempotent", self.text)
        # An advertised URL names one node: never another.
        self.assertEqual(directives(self.front_location("/nodes/"), "proxy_next_upstream"),
                         [["off"]])

    def test_hardening_is_the_single_node_s(self):
        def http_values(tree):
            http_block = find(tree, "http")[0][2]
            return {d: a for d, a, c in http_block if c is None and d not in (
                "include", "resolver", "resolver_timeout")}

        def main_values(tree):
            return {d: a for d, a, c in tree if c is None}
        single_http, cluster_http = http_values(self.single), http_values(self.tree)
        for name, value in single_http.items():
            self.assertEqual(cluster_http.get(name), value, name)
        for name in ("error_log", "worker_rlimit_nofile", "worker_processes"):
            self.assertEqual(main_values(self.tree)[name], main_values(self.single)[name], name)
        self.assertEqual(directives(find(self.tree, "events")[0][2], "worker_connections"),
                         directives(find(self.single, "events")[0][2], "worker_connections"))
        # The front server passes requests on as the single node's server does.
        single_server = [c for c in servers(self.single)][0]
        front = front_server(self.tree)
        for name in ("proxy_http_version", "proxy_connect_timeout", "proxy_request_buffering",
                     "proxy_buffering", "proxy_set_header"):
            self.assertEqual(directives(front, name), directives(single_server, name), name)
        # The same limits on the same kinds of location, advertised URLs included.
        single_ws = find(single_server, "location", "=", "/ws")[0][2]
        single_api = find(single_server, "location", "/api/")[0][2]
        nodes = self.front_location("/nodes/")
        ws_like = [self.front_location("/ws/"), self.front_location("=", "/ws"),
                   find(nodes, "location", "~", "^/nodes/(?<glint_node>[^/]+)/ws(/|$)")[0][2]]
        api_like = [self.front_location("/api/"),
                    find(nodes, "location", "~", "^/nodes/(?<glint_node>[^/]+)/api/")[0][2]]
        for loc in ws_like:
            for name in ("limit_conn", "proxy_set_header", "proxy_buffering",
                         "proxy_read_timeout", "proxy_send_timeout"):
                self.assertEqual(directives(loc, name), directives(single_ws, name), name)
        for loc in api_like:
            for name in ("limit_req", "limit_conn", "proxy_read_timeout"):
                self.assertEqual(directives(loc, name), directives(single_api, name), name)
        # Nothing turns request buffering off further down, nor lifts the body limit.
        for _, _, children in find(self.tree, "location"):
            self.assertNotIn(["off"], directives(children, "proxy_request_buffering"))
            self.assertEqual(directives(children, "client_max_body_size"), [])
        for children in servers(self.tree):
            self.assertEqual(directives(children, "client_max_body_size"), [])
        # The front's log keeps no query string (the single node's format, same name).
        self.assertEqual([a for _, a, _ in find(front, "access_log")], [])
        self.assertEqual(find(self.tree, "log_format"), find(self.single, "log_format"))

    def test_no_comment_points_outside_the_repository(self):
        for rel in ("docker/cluster/nginx.conf", "docker/cluster/compose.yaml",
                    "docker/nginx.d/gateway.conf"):
            self.assertNotIn("../shared", read(rel), rel)

    # ---- compose.yaml ------------------------------------------------------------------

    @unittest.skipUnless(yaml, NO_YAML)
    def test_compose(self):
        compose = yaml.safe_load(read("docker/cluster/compose.yaml"))
        services = compose["services"]
        self.assertEqual(set(services), {"postgres", "nginx"} | set(NODES))

        pg = services["postgres"]
        self.assertRegex(pg["image"], r"^postgres:15(\.\d+)*(-\w+)?$")
        self.assertIn("healthcheck", pg)
        self.assertIn("pg_isready", " ".join(pg["healthcheck"]["test"]))
        (data,) = [v for v in pg["volumes"] if v.split(":")[1] == "/var/lib/postgresql/data"]
        self.assertIn(data.split(":")[0], compose["volumes"])   # a named volume, not a folder
        self.assertNotIn("ports", pg)

        conf_nodes = map_block(self.tree, "$glint_node", "$glint_gateway")
        found = gateways(self.tree)
        documented = deploy_flags()
        for node in NODES:
            svc = services[node]
            build = svc["build"]
            root = os.path.normpath(os.path.join(SOURCE, "docker", "cluster", build["context"]))
            self.assertEqual(root, os.path.normpath(SOURCE), node)
            self.assertEqual(os.path.normpath(os.path.join(root, build["dockerfile"])),
                             os.path.join(os.path.normpath(SOURCE), "docker", "Dockerfile"))
            self.assertNotIn("ports", svc, node)        # nothing published but nginx
            argv = svc["command"]
            self.assertEqual(argv[:2], ["/opt/glint/build/cli/glint", "serve"], node)
            flags = {}
            for i, a in enumerate(argv[2:], 2):
                if a.startswith("--"):
                    flags[a] = argv[i + 1]
            self.assertLessEqual(set(flags), documented, "flags not in docs/deploy.md")
            self.assertEqual(flags["--host"], "0.0.0.0")
            self.assertEqual(flags["--node-id"], node)
            self.assertIn(node, conf_nodes)
            self.assertRegex(flags["--advertise-url"], r"/nodes/%s$" % node)
            self.assertTrue(flags["--store"].startswith("postgresql://"), flags["--store"])
            self.assertRegex(flags["--store"], r"@postgres:5432/")    # the service's name
            self.assertNotIn("PASSWORD", flags["--store"].upper())     # the password: PGPASSWORD
            self.assertIn("PGPASSWORD", svc["environment"])
            self.assertEqual(int(flags["--lease-ms"]), 3000)
            # The ports the node's gateway uses.
            (sets,) = [s for s in found.values() if s["$glint_rest"].startswith(node + ":")]
            self.assertEqual(sets["$glint_rest"], "%s:%s" % (node, flags["--port"]))
            self.assertEqual(sets["$glint_ws"], "%s:%s" % (node, flags["--ws-port"]))
            # Started once PostgreSQL answers.
            self.assertEqual(svc["depends_on"]["postgres"]["condition"], "service_healthy")

        web = services["nginx"]
        self.assertRegex(web["image"], r"^nginx:1\.2\d")
        mounts = {v.split(":")[0]: v.split(":")[1] for v in web["volumes"]}
        self.assertEqual(mounts.get("./nginx.conf"), "/etc/nginx/nginx.conf")
        self.assertEqual(mounts.get("../nginx.d"), "/etc/nginx/nginx.d")
        for name in re.findall(r"(?m)^\s*include\s+([^;\s]+)\s*;", self.text):
            self.assertTrue(name.startswith("nginx.d/"), name)
        published = {name: svc["ports"] for name, svc in services.items() if "ports" in svc}
        self.assertEqual(list(published), ["nginx"])
        (port,) = published["nginx"]
        self.assertEqual(str(port).split(":")[-1], listen_of(front_server(self.tree)))


# ---- fake nodes -----------------------------------------------------------------------------


WS_GUID = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11"


def ws_frame(payload, opcode=1, mask=False):
    head = bytes([0x80 | opcode])
    n = len(payload)
    bit = 0x80 if mask else 0
    head += bytes([bit | n]) if n < 126 else bytes([bit | 126]) + struct.pack("!H", n)
    if not mask:
        return head + payload
    key = os.urandom(4)
    return head + key + bytes(b ^ key[i % 4] for i, b in enumerate(payload))


def read_ws_frame(sock):
    """(opcode, payload) of one frame (payloads under 64 KiB)."""
    def exactly(n):
        out = b""
        while len(out) < n:
            chunk = sock.recv(n - len(out))
            if not chunk:
                raise ConnectionError("closed inside a frame")
            out += chunk
        return out
    b0, b1 = exactly(2)
    n = b1 & 0x7F
    if n == 126:
        n, = struct.unpack("!H", exactly(2))
    key = exactly(4) if b1 & 0x80 else None
    payload = exactly(n)
    if key:
        payload = bytes(b ^ key[i % 4] for i, b in enumerate(payload))
    return b0 & 0x0F, payload


class FakeNode:
    """One `glint serve`: REST on one port, the WebSocket on another, each answering with the
    node's name and what it received."""

    def __init__(self, name):
        self.name = name
        self.seen = []          # REST: {"method", "path", "headers", "body"}
        self.upgrades = []      # WebSocket: {"line", "headers"}
        node = self

        class Rest(http.server.BaseHTTPRequestHandler):
            def handle_one(self):
                length = int(self.headers.get("Content-Length") or 0)
                body = self.rfile.read(length) if length else b""
                record = {"node": node.name, "method": self.command, "path": self.path,
                          "headers": {k.lower(): v for k, v in self.headers.items()},
                          "body": len(body)}
                node.seen.append(record)
                out = json.dumps(record).encode()
                self.send_response(200)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(out)))
                self.send_header("Connection", "close")
                self.end_headers()
                self.wfile.write(out)

            do_GET = do_POST = do_PUT = do_DELETE = do_PATCH = handle_one

            def log_message(self, *args):
                pass

        self.rest = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Rest)
        self.rest.daemon_threads = True
        self.rest_port = self.rest.server_address[1]
        self.ws = socket.create_server(("127.0.0.1", 0))
        self.ws_port = self.ws.getsockname()[1]
        self.conns = []
        self.alive = True
        threading.Thread(target=self.rest.serve_forever, daemon=True).start()
        threading.Thread(target=self.accept, daemon=True).start()

    def accept(self):
        while True:
            try:
                conn, _ = self.ws.accept()
            except OSError:
                return
            self.conns.append(conn)
            threading.Thread(target=self.serve_ws, args=(conn,), daemon=True).start()

    def serve_ws(self, conn):
        try:
            with conn:
                head = b""
                while b"\r\n\r\n" not in head:
                    chunk = conn.recv(4096)
                    if not chunk:
                        return
                    head += chunk
                lines = head.partition(b"\r\n\r\n")[0].decode("latin-1").split("\r\n")
                headers = {k.strip().lower(): v.strip() for k, _, v in
                           (line.partition(":") for line in lines[1:])}
                self.upgrades.append({"line": lines[0], "headers": headers})
                accept = base64.b64encode(hashlib.sha1(
                    (headers.get("sec-websocket-key", "") + WS_GUID).encode()).digest()).decode()
                conn.sendall(("HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\n"
                              "Connection: Upgrade\r\nSec-WebSocket-Accept: %s\r\n"
                              "X-Glint-Node: %s\r\n\r\n" % (accept, self.name)).encode())
                conn.sendall(ws_frame(self.name.encode()))
                while True:     # echo text frames, answer a close
                    opcode, payload = read_ws_frame(conn)
                    if opcode == 8:
                        conn.sendall(ws_frame(payload, opcode=8))
                        return
                    conn.sendall(ws_frame(payload, opcode=opcode))
        except OSError:
            pass

    def kill(self):
        """As a process that died: both ports refuse from now on, open sockets are cut."""
        self.alive = False
        self.rest.shutdown()
        self.rest.server_close()
        try:   # wakes the thread in accept(); a close alone would leave the socket listening
            self.ws.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self.ws.close()
        for conn in self.conns:
            try:
                conn.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    def close(self):
        if self.alive:
            self.kill()


class FakeDns(threading.Thread):
    """A DNS server on a loopback UDP port: A records of `names` (all 127.0.0.1), NXDOMAIN for
    any other name (a stopped compose service)."""

    def __init__(self, names):
        super().__init__(daemon=True)
        self.names = set(names)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.asked = []

    def run(self):
        while True:
            try:
                query, peer = self.sock.recvfrom(4096)
            except OSError:
                return
            qid = query[:2]
            pos, labels = 12, []
            while query[pos]:
                labels.append(query[pos + 1:pos + 1 + query[pos]].decode())
                pos += 1 + query[pos]
            question = query[12:pos + 5]
            qtype, = struct.unpack("!H", query[pos + 1:pos + 3])
            name = ".".join(labels)
            self.asked.append(name)
            if name in self.names and qtype == 1:
                answer = b"\xc0\x0c" + struct.pack("!HHIH", 1, 1, 1, 4) + socket.inet_aton(
                    "127.0.0.1")
                reply = qid + struct.pack("!HHHHH", 0x8180, 1, 1, 0, 0) + question + answer
            elif name in self.names:     # known, but no such record (AAAA): NOERROR, empty
                reply = qid + struct.pack("!HHHHH", 0x8180, 1, 0, 0, 0) + question
            else:
                reply = qid + struct.pack("!HHHHH", 0x8183, 1, 0, 0, 0) + question
            self.sock.sendto(reply, peer)

    def close(self):
        self.sock.close()


# ---- the cluster, run -----------------------------------------------------------------------


def local_cluster_conf(node_ports, front_port, dns_port=None, valid=None):
    """docker/cluster/nginx.conf made this machine's: each gateway on a free loopback port, each
    node name's ports those of node_ports ({name: (rest port, WebSocket port)}) on 127.0.0.1 (or,
    with dns_port, the name kept for the DNS server there), the front on front_port. Also used by
    tests/cluster/test_cluster.py in front of real nodes."""
    text = cluster_conf()
    tree = nginx_parse(text)
    found = gateways(tree)
    for address in found:     # the gateways' ports, wherever they appear
        text = re.sub(r"(?<![\d.])%s(?!\d)" % re.escape(address),
                      "127.0.0.1:%d" % free_port(), text)
    for sets in found.values():
        for var, index in (("$glint_rest", 0), ("$glint_ws", 1)):
            host, _ = sets[var].rsplit(":", 1)
            port = node_ports[host][index]
            target = ("%s:%d" % (host, port)) if dns_port else ("127.0.0.1:%d" % port)
            text = re.sub(r"(?<![\w.-])%s(?!\d)" % re.escape(sets[var]), target, text)
    front = listen_of(front_server(tree))
    text, n = re.subn(r"(?m)^(\s*listen\s+)%s;" % re.escape(front),
                      r"\g<1>127.0.0.1:%d;" % front_port, text)
    assert n == 1, "the front server's listen"
    if dns_port:
        text, n = re.subn(r"(?m)^(\s*resolver\s+)\S+", r"\g<1>127.0.0.1:%d" % dns_port, text)
        assert n == 1, "the resolver"
    if valid:
        text, n = re.subn(r"(?m)^(\s*resolver\s.*\bvalid=)\w+", r"\g<1>" + valid, text)
        assert n == 1, "the resolver's valid="
    return text


class Cluster:
    """docker/cluster/nginx.conf, run in the foreground as one process in front of three fake
    nodes. Its addresses made this machine's: each node name (or, with `dns`, each node's port
    only, the name left for the fake DNS server) and each gateway's and the front's port."""

    def __init__(self, tmp, dns=None, valid=None):
        self.tmp = tmp
        self.nodes = {name: FakeNode(name) for name in NODES}
        self.port = free_port()
        text = local_cluster_conf(
            {name: (node.rest_port, node.ws_port) for name, node in self.nodes.items()},
            self.port, dns_port=dns.port if dns else None, valid=valid)
        self.nginx = Nginx(nginx_local(text, tmp, daemon=True), tmp, self.port)
        try:
            self.nginx.wait_ready()
        except Exception:
            self.close()
            raise

    def close(self):
        self.nginx.stop()
        for node in self.nodes.values():
            node.close()

    def source(self):
        """A loopback address of its own for each request, so that nginx's per-address rate
        limit (20 a second, bursts of 40) does not meet the hundreds of requests below."""
        self.sources = getattr(self, "sources", 0) + 1
        return "127.0.%d.%d" % (1 + self.sources // 250 % 250, 1 + self.sources % 250)

    def request(self, method, path, body=None, headers=None, source=None):
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=20,
                                          source_address=(source or self.source(), 0))
        try:
            conn.request(method, path, body=body, headers=headers or {})
            response = conn.getresponse()
            return response.status, dict(response.getheaders()), response.read()
        finally:
            conn.close()

    def rest_node(self, method, path, body=None, source=None):
        """The node that answered (its JSON), or raises with what nginx said."""
        status, _, answer = self.request(method, path, body, source=source)
        if status != 200:
            raise AssertionError("%s %s: %d %s" % (method, path, status, answer[:200]))
        return json.loads(answer)

    def ws_node(self, path, origin="http://localhost:8088"):
        """A real upgrade through nginx: the node named in the 101 and in its first frame, after
        a masked frame went there and back."""
        key = base64.b64encode(os.urandom(16)).decode()
        with socket.create_connection(("127.0.0.1", self.port), timeout=20) as s:
            s.sendall(("GET %s HTTP/1.1\r\nHost: localhost:8088\r\nUpgrade: websocket\r\n"
                       "Connection: Upgrade\r\nSec-WebSocket-Key: %s\r\n"
                       "Sec-WebSocket-Version: 13\r\nOrigin: %s\r\n\r\n"
                       % (path, key, origin)).encode())
            head = b""
            while b"\r\n\r\n" not in head:
                chunk = s.recv(1)
                if not chunk:
                    raise AssertionError("%s: closed after %r" % (path, head))
                head += chunk
            lines = head.decode("latin-1").split("\r\n")
            if not lines[0].startswith("HTTP/1.1 101"):
                raise AssertionError("%s: %s" % (path, lines[0]))
            headers = {k.strip().lower(): v.strip() for k, _, v in
                       (line.partition(":") for line in lines[1:] if line)}
            want = base64.b64encode(hashlib.sha1((key + WS_GUID).encode()).digest()).decode()
            assert headers["sec-websocket-accept"] == want, headers
            opcode, hello = read_ws_frame(s)
            assert opcode == 1 and hello.decode() == headers["x-glint-node"], (opcode, hello)
            s.sendall(ws_frame(b"ping " + path.encode(), mask=True))
            opcode, echoed = read_ws_frame(s)
            assert echoed == b"ping " + path.encode(), echoed
            s.sendall(ws_frame(b"", opcode=8, mask=True))
            return hello.decode()


@unittest.skipUnless(NGINX, NO_NGINX)
class ClusterSyntax(unittest.TestCase):
    """`nginx -t` on docker/cluster/nginx.conf, node names made 127.0.0.1."""

    def loopback(self, text):
        return re.sub(r"(?<![\w.-])node-\d+:(\d+)", r"127.0.0.1:\1", text)

    def test_nginx_t_inlined(self):
        with tempfile.TemporaryDirectory() as tmp:
            proc = run_nginx_t(nginx_local(self.loopback(cluster_conf()), tmp), tmp)
            self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
            self.assertIn("test is successful", proc.stderr)

    def test_nginx_t_with_its_includes(self):
        # As compose mounts them: nginx.d/ beside nginx.conf (/etc/nginx).
        with tempfile.TemporaryDirectory() as tmp:
            shutil.copytree(os.path.join(SOURCE, "docker", "nginx.d"),
                            os.path.join(tmp, "nginx.d"))
            text = self.loopback(read("docker/cluster/nginx.conf"))
            proc = run_nginx_t(nginx_local(text, tmp), tmp)
            self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)


@unittest.skipUnless(NGINX, NO_NGINX)
class ClusterRouting(unittest.TestCase):
    """The cluster conf in front of three fake nodes; a fresh nginx and fresh nodes each test."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.cluster = Cluster(self.tmp.name)
        self.ids = random_ids()

    def tearDown(self):
        self.cluster.close()
        self.tmp.cleanup()

    def where(self, doc):
        """{"ws", "doc", "render"}: the node each of a document's requests reached."""
        c = self.cluster
        ws = c.ws_node("/ws/" + doc)
        rest = c.rest_node("GET", "/api/docs/" + doc)
        self.assertEqual(rest["path"], "/api/docs/" + doc)
        render = c.rest_node("GET", "/api/docs/%s/render?size=64x64&light=0,1,0.15" % doc)
        self.assertEqual(render["path"], "/api/docs/%s/render?size=64x64&light=0,1,0.15" % doc)
        return {"ws": ws, "doc": rest["node"], "render": render["node"]}

    def test_a_document_s_requests_reach_one_node(self):
        owner = {}
        for doc in self.ids:
            seen = self.where(doc)
            self.assertEqual(len(set(seen.values())), 1, (doc, seen))
            owner[doc] = seen["ws"]
        # The node's WebSocket saw the document in the path, as sent.
        paths = {u["line"] for n in self.cluster.nodes.values() for u in n.upgrades}
        self.assertEqual(paths, {"GET /ws/%s HTTP/1.1" % d for d in self.ids})
        counts = {n: list(owner.values()).count(n) for n in NODES}
        self.assertTrue(all(counts.values()), counts)   # every node gets documents
        print("\n  %d ids over the nodes: %s" % (len(self.ids), counts), file=sys.stderr)

    def test_advertised_url_reaches_its_node(self):
        c = self.cluster
        for node in NODES:
            seen = c.rest_node("GET", "/nodes/%s/api/config" % node)
            self.assertEqual((seen["node"], seen["path"]), (node, "/api/config"))
            seen = c.rest_node("GET", "/nodes/%s/api/docs/%s?token=T" % (node, self.ids[0]))
            self.assertEqual((seen["node"], seen["path"]),
                             (node, "/api/docs/%s?token=T" % self.ids[0]))
            seen = c.rest_node("POST", "/nodes/%s/api/docs/%s/ops" % (node, self.ids[0]), b"{}")
            self.assertEqual((seen["node"], seen["method"]), (node, "POST"))
            self.assertEqual(c.rest_node("GET", "/nodes/%s/index.html" % node)["node"], node)
            # Whatever node the ring gives the document: the URL's node; the old path too.
            self.assertEqual(c.ws_node("/nodes/%s/ws/%s" % (node, self.ids[0])), node)
            self.assertEqual(c.ws_node("/nodes/%s/ws" % node), node)
        upgrades = [u["line"] for u in c.nodes["node-2"].upgrades]
        self.assertEqual(upgrades, ["GET /ws/%s HTTP/1.1" % self.ids[0], "GET /ws HTTP/1.1"])
        for path in ("/nodes/node-9/api/config", "/nodes/", "/nodes/node-2"):
            status, _, _ = c.request("GET", path)
            self.assertEqual(status, 404, path)

    def test_lists_config_and_files_reach_any_node(self):
        for path in ("/api/docs", "/api/config", "/index.html"):
            nodes = {self.cluster.rest_node("GET", path)["node"] for _ in range(30)}
            self.assertGreater(len(nodes), 1, path)

    def test_a_dead_node_s_documents_move_and_no_other(self):
        before = {doc: self.where(doc)["ws"] for doc in self.ids}
        moved = [doc for doc, node in before.items() if node == "node-2"]
        self.assertTrue(moved, before)
        self.cluster.nodes["node-2"].kill()
        for doc in self.ids:
            seen = self.where(doc)
            self.assertEqual(len(set(seen.values())), 1, (doc, seen))
            if doc in moved:
                self.assertNotEqual(seen["ws"], "node-2", doc)
            else:
                self.assertEqual(seen["ws"], before[doc], doc)
        # And while node 2 is out of the ring, lists still answer.
        for _ in range(10):
            self.assertNotEqual(self.cluster.rest_node("GET", "/api/docs")["node"], "node-2")

    def test_a_post_to_a_dead_node_is_not_sent_elsewhere(self):
        owner = {doc: self.cluster.rest_node("GET", "/api/docs/" + doc)["node"]
                 for doc in self.ids}
        doc = [d for d, n in owner.items() if n == "node-2"][0]
        self.cluster.nodes["node-2"].kill()
        for node in self.cluster.nodes.values():
            node.seen.clear()
        status, headers, body = self.cluster.request("POST", "/api/docs/%s/ops" % doc, b"{}",
                                                     {"Content-Type": "application/json"})
        self.assertEqual(status, 502, body)
        self.assertEqual(json.loads(body)["error"]["code"], "unavailable")
        self.assertEqual(headers.get("Retry-After"), "1")
        self.assertEqual([s for n in self.cluster.nodes.values() for s in n.seen], [])
        # The node is out of the ring now: the retry reaches the next node, the one GETs reach.
        again = self.cluster.rest_node("POST", "/api/docs/%s/ops" % doc, b"{}")
        self.assertNotEqual(again["node"], "node-2")
        self.assertEqual(self.cluster.rest_node("GET", "/api/docs/" + doc)["node"], again["node"])

    def test_large_body_passes_both_hops(self):
        body = os.urandom(2 * 1024 * 1024)   # over nginx's default 1m, which a gateway must lift
        seen = self.cluster.rest_node("POST", "/api/docs/%s/layers/0/color" % self.ids[0], body)
        self.assertEqual(seen["body"], len(body))
        self.assertEqual(seen["headers"]["content-length"], str(len(body)))
        status, _, answer = self.cluster.request("POST", "/api/docs/%s/ops" % self.ids[0],
                                                 b"x" * (32 * 1024 * 1024 + 1))
        self.assertEqual(status, 413)
        self.assertEqual(json.loads(answer)["error"]["code"], "too-large")

    def test_the_client_s_headers_reach_the_node(self):
        c = self.cluster
        seen = c.rest_node("GET", "/api/docs/" + self.ids[0], source="127.0.0.9")
        self.assertEqual(seen["headers"]["host"], "127.0.0.1:%d" % c.port)
        self.assertEqual(seen["headers"]["x-real-ip"], "127.0.0.9")
        self.assertEqual(seen["headers"]["x-forwarded-for"], "127.0.0.9")
        self.assertEqual(seen["headers"]["x-forwarded-proto"], "http")
        self.assertEqual(seen["headers"].get("connection"), "close")
        node = c.ws_node("/ws/" + self.ids[0])
        upgrade = c.nodes[node].upgrades[-1]["headers"]
        self.assertEqual(upgrade["upgrade"], "websocket")
        self.assertEqual(upgrade["connection"].lower(), "upgrade")
        self.assertEqual(upgrade["origin"], "http://localhost:8088")
        self.assertEqual(upgrade["host"], "localhost:8088")
        self.assertEqual(upgrade["x-forwarded-for"], "127.0.0.1")

    def test_the_log_names_the_gateway_and_no_query_string(self):
        c = self.cluster
        c.rest_node("GET", "/api/docs/%s?token=SECRETSECRET" % self.ids[0])
        deadline = time.time() + 10
        while "/api/docs/%s " % self.ids[0] not in c.nginx.log() and time.time() < deadline:
            time.sleep(0.02)
        log = c.nginx.log()
        self.assertIn('"GET /api/docs/%s HTTP/1.1" 200' % self.ids[0], log)
        self.assertNotIn("SECRETSECRET", log)
        self.assertEqual(len(re.findall(r"/api/docs/%s " % re.escape(self.ids[0]), log)), 1,
                         "logged once, by the front server")


@unittest.skipUnless(NGINX, NO_NGINX)
class ClusterDns(unittest.TestCase):
    """Node names resolved when a request comes, by a fake DNS server; then node-2's name goes
    (compose removed its container)."""

    def test_a_name_that_stops_resolving_is_a_dead_node(self):
        dns = FakeDns(NODES)
        dns.start()
        with tempfile.TemporaryDirectory() as tmp:
            cluster = Cluster(tmp, dns=dns, valid="1s")
            try:
                ids = random_ids(30)
                before = {}
                for doc in ids:
                    before[doc] = cluster.ws_node("/ws/" + doc)
                    self.assertEqual(cluster.rest_node("GET", "/api/docs/" + doc)["node"],
                                     before[doc], doc)
                self.assertEqual(set(before.values()), set(NODES))
                self.assertEqual(set(dns.asked), set(NODES))
                dns.names.discard("node-2")
                # Past the copy's resolver valid=1s: until nginx asks again and hears no, a
                # loaded machine may take a moment longer than the second.
                moved = next(doc for doc in ids if before[doc] == "node-2")
                deadline = time.time() + 15
                while cluster.ws_node("/ws/" + moved) == "node-2" and time.time() < deadline:
                    time.sleep(0.2)
                for doc in ids:
                    ws = cluster.ws_node("/ws/" + doc)
                    rest = cluster.rest_node("GET", "/api/docs/" + doc)["node"]
                    self.assertEqual(ws, rest, doc)
                    if before[doc] == "node-2":
                        self.assertNotEqual(ws, "node-2", doc)
                    else:
                        self.assertEqual(ws, before[doc], doc)
            finally:
                cluster.close()
                dns.close()


if __name__ == "__main__":
    main_with_source(sys.modules[__name__])
