"""Checks docker/ without a Docker engine: the files agree with each other, with the README's
scripts and with the server's documented flags, and nginx.conf works.

Run by ctest: python3 test_docker_files.py --source REPO_ROOT [unittest args]

* Dockerfile: Debian 12, runs scripts/install-deps.sh and scripts/build.sh (the scripts the
  README's commands run, so the image and a developer's build cannot drift), serves as a
  non-root user with /data a volume, with flags that docs/protocol.md documents.
* compose.yaml: builds that Dockerfile, mounts that nginx.conf, publishes one port (nginx's).
* nginx.conf: upstreams and ports match the other two files; the hardening is there; the access
  log never holds a query string (`?token=` is a capability).
* When `nginx` is installed (the test never installs it): `nginx -t` on a copy whose upstream
  host is 127.0.0.1 and whose pid, logs and temporary folders sit in a temporary folder; then
  that copy runs against fake upstreams, and REST, static files and the WebSocket upgrade go
  through it. Without nginx those tests are skipped, saying so.
"""
import base64
import http.client
import http.server
import json
import os
import re
import shlex
import socket
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from nginx_util import (NGINX, NO_NGINX, Nginx, directives, find, main_with_source,  # noqa: E402
                        nginx_copy, nginx_parse, read_conf, seconds, server_block)

SOURCE = None


def read(rel):
    with open(os.path.join(SOURCE, rel)) as f:
        return f.read()


def read_nginx_conf():
    """docker/nginx.conf with the nginx.d/ snippets it includes in place (nginx_util.read_conf)."""
    return read_conf(os.path.join(SOURCE, "docker", "nginx.conf"), os.path.join(SOURCE, "docker"))


# ---- Dockerfile ----------------------------------------------------------------------------


def dockerfile_instructions(text):
    """[(INSTRUCTION, arguments)] with comments dropped and continuation lines joined."""
    out, current = [], ""
    for line in text.splitlines():
        if not current and line.lstrip().startswith("#"):
            continue
        if line.rstrip().endswith("\\"):
            current += line.rstrip()[:-1] + " "
            continue
        current += line
        if current.strip():
            word, _, rest = current.strip().partition(" ")
            out.append((word.upper(), rest.strip()))
        current = ""
    return out


def dockerfile_env(instructions):
    env = {}
    for word, rest in instructions:
        if word in ("ENV", "ARG"):
            for item in shlex.split(rest):
                if "=" in item:
                    key, value = item.split("=", 1)
                    env[key] = value
    return env


def expand(value, env):
    """${VAR:-default}, ${VAR} and $VAR with the Dockerfile's ENV defaults."""
    def one(m):
        name = m.group(1) or m.group(3)
        return env.get(name, m.group(2) or "")
    return re.sub(r"\$\{(\w+)(?::-([^}]*))?\}|\$(\w+)", one, value)


def serve_command(instructions):
    """The argv of the image's `glint serve`, its variables expanded."""
    cmds = [rest for word, rest in instructions if word in ("CMD", "ENTRYPOINT")]
    assert cmds, "the Dockerfile has no CMD"
    argv = []
    for rest in cmds:
        argv += json.loads(rest) if rest.startswith("[") else ["/bin/sh", "-c", rest]
    if argv[:2] == ["/bin/sh", "-c"] or argv[:2] == ["sh", "-c"]:
        argv = shlex.split(argv[2])
    if argv and argv[0] == "exec":
        argv = argv[1:]
    env = dockerfile_env(instructions)
    return [expand(a, env) for a in argv]


def image_serve_flags():
    """{--flag: [values]} of the image's `glint serve`."""
    argv = serve_command(dockerfile_instructions(read("docker/Dockerfile")))
    assert "serve" in argv, argv
    return flag_values(argv[argv.index("serve") + 1:])


def flag_values(argv):
    """{--flag: [values]} of an argv of `--flag value` pairs."""
    flags = {}
    for i, a in enumerate(argv):
        if a.startswith("--"):
            value = argv[i + 1] if i + 1 < len(argv) and not argv[i + 1].startswith("--") else None
            flags.setdefault(a, []).append(value)
    return flags


# ---- compose.yaml --------------------------------------------------------------------------


def compose_services(text):
    """{service: its lines} for the top-level `services:` map (a two-space-indented subset of
    YAML, as compose.yaml is written; no YAML parser is installed)."""
    services, name, inside = {}, None, False
    for line in text.splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        indent = len(line) - len(line.lstrip())
        if indent == 0:
            inside = line.startswith("services:")
            name = None
            continue
        if inside and indent == 2 and line.rstrip().endswith(":"):
            name = line.strip()[:-1]
            services[name] = []
        elif inside and name:
            services[name].append(line)
    return services


def yaml_key(lines, key):
    """The scalar value of `key: value`, or the items of `key:` followed by `- item` lines."""
    for i, line in enumerate(lines):
        m = re.match(r"\s*%s:\s*(.*)$" % re.escape(key), line)
        if not m:
            continue
        value = m.group(1).split(" #")[0].strip()
        if value.startswith("["):
            return [v.strip().strip("\"'") for v in value[1:-1].split(",") if v.strip()]
        if value:
            return value.strip("\"'")
        indent = len(line) - len(line.lstrip())
        items = []
        for nxt in lines[i + 1:]:
            if len(nxt) - len(nxt.lstrip()) <= indent:
                break
            if nxt.strip().startswith("- "):
                items.append(nxt.strip()[2:].split(" #")[0].strip().strip("\"'"))
        return items
    return None


# nginx.conf is parsed and rewritten by nginx_util.py (shared with test_nginx_slow_clients.py).


class DockerFiles(unittest.TestCase):
    """The files, and the repository they come from."""

    @classmethod
    def setUpClass(cls):
        cls.dockerfile = read("docker/Dockerfile")
        cls.instructions = dockerfile_instructions(cls.dockerfile)
        cls.compose = read("docker/compose.yaml")
        cls.services = compose_services(cls.compose)
        cls.conf = read_nginx_conf()
        cls.tree = nginx_parse(cls.conf)

    def runs(self):
        return [rest for word, rest in self.instructions if word == "RUN"]

    def serve_flags(self):
        return image_serve_flags()

    def glint_service(self):
        """compose's service built from the Dockerfile (nginx.conf's upstream host)."""
        built = [name for name, lines in self.services.items() if yaml_key(lines, "build")
                 is not None]
        self.assertEqual(len(built), 1, self.services.keys())
        return built[0]

    # ---- Dockerfile: the README's scripts --------------------------------------------------

    def test_base_is_debian_12(self):
        froms = [rest.split()[0] for word, rest in self.instructions if word == "FROM"]
        self.assertTrue(froms, "no FROM")
        for image in froms:
            self.assertRegex(image, r"^debian:(12|bookworm)(-slim)?(@sha256:\w+)?$")

    def test_runs_the_readme_scripts(self):
        runs = " ".join(self.runs())
        self.assertRegex(runs, r"\bscripts/install-deps\.sh\b")
        self.assertRegex(runs, r"\bscripts/build\.sh\b")
        # No package list or build of its own, which could drift from the scripts.
        self.assertNotRegex(runs, r"apt-get\s+install|\bapt\s+install|\bcmake\b|\bninja\b")
        # The README's commands run the very same scripts.
        readme = read("README.md")
        for script in re.findall(r"bash (scripts/\w+\.sh)", readme):
            text = read(script)
            self.assertIn("scripts/install-deps.sh", text, script)
            self.assertIn("scripts/build.sh", text, script)
        self.assertRegex(readme, r"bash scripts/run\.sh")

    def test_build_folder_holds_the_served_binary(self):
        runs = " ".join(self.runs())
        m = re.search(r"scripts/build\.sh\s+(\S+)", runs)
        self.assertTrue(m, runs)
        build = m.group(1)
        argv = serve_command(self.instructions)
        self.assertEqual(argv[0], build.rstrip("/") + "/cli/glint", argv)

    def test_serve_flags(self):
        flags = self.serve_flags()
        self.assertEqual(flags.get("--host"), ["0.0.0.0"])
        self.assertEqual(flags.get("--data"), ["/data"])
        self.assertEqual(flags.get("--public-ws-url"), ["/ws"])
        self.assertEqual(flags.get("--origin"), ["http://localhost:8088"])
        self.assertIn("GLINT_ORIGIN", self.dockerfile)  # the public origin, set by compose
        self.assertTrue(flags.get("--port") and flags.get("--ws-port"))

    def test_serve_flags_are_documented(self):
        protocol = read("docs/protocol.md")
        m = re.search(r"`glint serve ([^`]*)`", protocol)
        self.assertTrue(m, "docs/protocol.md has no `glint serve ...` synopsis")
        documented = set(re.findall(r"--[\w-]+", m.group(1)))
        self.assertLessEqual(set(self.serve_flags()), documented)
        deploy = read("docs/deploy.md")
        for flag in documented:
            self.assertIn("`" + flag, deploy, "docs/deploy.md does not explain " + flag)

    def test_non_root_with_a_data_volume(self):
        users = [rest for word, rest in self.instructions if word == "USER"]
        self.assertTrue(users, "no USER: the server would run as root")
        self.assertNotIn(users[-1].split(":")[0], ("root", "0"))
        volumes = " ".join(rest for word, rest in self.instructions if word == "VOLUME")
        self.assertIn("/data", volumes)

    def test_dockerignore_keeps_build_trees_out(self):
        # compose's context is the repository root; BuildKit reads docker/Dockerfile.dockerignore.
        ignore = read("docker/Dockerfile.dockerignore").split()
        for pattern in ("build*", ".git", "glint-data"):
            self.assertIn(pattern, ignore)

    # ---- compose.yaml ----------------------------------------------------------------------

    def test_compose_builds_the_dockerfile(self):
        lines = self.services[self.glint_service()]
        context = yaml_key(lines, "context")
        dockerfile = yaml_key(lines, "dockerfile")
        root = os.path.normpath(os.path.join(SOURCE, "docker", context))
        self.assertEqual(root, os.path.normpath(SOURCE))
        self.assertEqual(os.path.normpath(os.path.join(root, dockerfile)),
                         os.path.join(os.path.normpath(SOURCE), "docker", "Dockerfile"))
        self.assertIn("GLINT_ORIGIN", "\n".join(lines))
        self.assertTrue(any(v.endswith(":/data") for v in yaml_key(lines, "volumes")))

    def test_compose_mounts_nginx_conf(self):
        mounts = [v for lines in self.services.values() for v in (yaml_key(lines, "volumes") or [])
                  if v.split(":")[0] == "./nginx.conf"]
        self.assertEqual(len(mounts), 1, self.services)
        self.assertEqual(mounts[0].split(":")[1], "/etc/nginx/nginx.conf")
        # The snippets nginx.conf includes (relative to its folder, /etc/nginx), beside it.
        snippets = [v for lines in self.services.values()
                    for v in (yaml_key(lines, "volumes") or []) if v.split(":")[0] == "./nginx.d"]
        self.assertEqual([v.split(":")[1] for v in snippets], ["/etc/nginx/nginx.d"])
        for name in re.findall(r"(?m)^\s*include\s+([^;\s]+)\s*;", read("docker/nginx.conf")):
            self.assertTrue(name.startswith("nginx.d/"), name)
            self.assertTrue(os.path.isfile(os.path.join(SOURCE, "docker", name)), name)

    def test_compose_publishes_one_port(self):
        published = {name: yaml_key(lines, "ports") for name, lines in self.services.items()
                     if yaml_key(lines, "ports")}
        self.assertEqual(len(published), 1, published)
        (name, ports), = published.items()
        self.assertEqual(len(ports), 1, ports)
        self.assertNotEqual(name, self.glint_service(), "the server itself is published")
        container_port = ports[0].split(":")[-1]
        listens = [a[0] for a in directives(server_block(self.tree), "listen")]
        self.assertEqual([l.split(":")[-1] for l in listens], [container_port])

    # ---- nginx.conf ------------------------------------------------------------------------

    def upstream_ports(self):
        """{upstream name: (host, port)}"""
        out = {}
        for _, args, children in find(self.tree, "upstream"):
            (server,), = [a[:1] for a in directives(children, "server")]
            host, port = server.rsplit(":", 1)
            out[args[0]] = (host, int(port))
        return out

    def location(self, *args):
        found = find(self.tree, "location", *args)
        self.assertEqual(len(found), 1, args)
        return found[0][2]

    def proxied_to(self, children):
        (target,), = directives(children, "proxy_pass")
        return self.upstream_ports()[re.match(r"http://([\w.-]+)$", target).group(1)]

    def test_upstreams_are_the_served_ports(self):
        flags = self.serve_flags()
        service = self.glint_service()
        self.assertEqual(self.proxied_to(self.location("=", "/ws")),
                         (service, int(flags["--ws-port"][0])))
        self.assertEqual(self.proxied_to(self.location("/api/")), (service, int(flags["--port"][0])))
        self.assertEqual(self.proxied_to(self.location("/")), (service, int(flags["--port"][0])))

    def test_websocket_upgrade(self):
        ws = self.location("=", "/ws")
        headers = {a[0].lower(): a[1] for a in directives(ws, "proxy_set_header")}
        self.assertEqual(headers.get("upgrade"), "$http_upgrade")
        self.assertIn(headers.get("connection"), ("$connection_upgrade", "upgrade"))
        self.assertIn("x-forwarded-for", headers)  # the server block's list is not inherited
        self.assertEqual(directives(ws, "proxy_buffering"), [["off"]])
        (timeout,), = directives(ws, "proxy_read_timeout")
        self.assertGreaterEqual(seconds(timeout), 3600)
        http_version = directives(ws, "proxy_http_version") or \
            directives(server_block(self.tree), "proxy_http_version")
        self.assertEqual(http_version, [["1.1"]])

    def test_hardening(self):
        http = find(self.tree, "http")[0][2]
        server = server_block(self.tree)

        def value(name):
            found = directives(server, name) or directives(http, name)
            self.assertTrue(found, name)
            return found[0]
        self.assertEqual(value("client_max_body_size"), ["32m"])
        self.assertLessEqual(seconds(value("client_header_timeout")[0]), 10)
        self.assertLessEqual(seconds(value("client_body_timeout")[0]), 10)
        self.assertEqual(value("large_client_header_buffers"), ["4", "16k"])
        self.assertEqual(value("proxy_request_buffering"), ["on"])
        self.assertTrue(directives(http, "limit_req_zone") and directives(http, "limit_conn_zone"))
        api = self.location("/api/")
        self.assertTrue(directives(api, "limit_req") and directives(api, "limit_conn"))
        self.assertTrue(directives(self.location("=", "/ws"), "limit_conn"))
        # Nothing turns request buffering off further down, nor lifts the body limit.
        for _, _, children in find(self.tree, "location"):
            self.assertNotIn(["off"], directives(children, "proxy_request_buffering"))
            self.assertEqual(directives(children, "client_max_body_size"), [])
        self.assertRegex(self.conf, r"Transfer-Encoding and\s+(#\s*)?Content-Length")

    def test_access_log_holds_no_query_string(self):
        formats = {a[0]: " ".join(a[1:]) for a in directives(find(self.tree, "http")[0][2],
                                                               "log_format")}
        logs = [a for _, a, _ in find(self.tree, "access_log")]
        self.assertTrue(logs, "no access_log: nginx would use the combined format ($request)")
        for args in logs:
            if args[0] == "off":
                continue
            self.assertGreater(len(args), 1, "access_log %s uses the combined format" % args[0])
            fmt = formats[args[1]]
            self.assertIn("$uri", fmt)
            for leak in ("$request ", "$request\"", "$request_uri", "$args", "$query_string",
                         "$arg_", "$is_args", "$http_referer", "$http_authorization"):
                self.assertNotIn(leak, fmt + " ", "log_format %s logs %s" % (args[1], leak))
        (level,), = [a[1:] for _, a, _ in find(self.tree, "error_log")]
        self.assertIn(level, ("crit", "alert", "emerg"))  # below crit, lines carry $request


@unittest.skipUnless(NGINX, NO_NGINX)
class NginxSyntax(unittest.TestCase):
    """`nginx -t` on the real file, its upstream host and paths redirected."""

    def test_nginx_t(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "nginx.conf")
            with open(path, "w") as f:
                f.write(nginx_copy(read_nginx_conf(), tmp, "glint"))
            proc = subprocess.run([NGINX, "-t", "-p", tmp, "-e", os.path.join(tmp, "startup.log"),
                                   "-c", path], capture_output=True, text=True, timeout=60)
            self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
            self.assertIn("test is successful", proc.stderr)


# ---- fake upstreams ------------------------------------------------------------------------


class FakeRest(http.server.BaseHTTPRequestHandler):
    """glint serve --port: answers every request with what it received."""
    seen = []

    def handle_one(self):
        length = int(self.headers.get("Content-Length") or 0)
        body = self.rfile.read(length) if length else b""
        record = {"method": self.command, "path": self.path,
                  "headers": {k.lower(): v for k, v in self.headers.items()}, "body": len(body)}
        FakeRest.seen.append(record)
        out = json.dumps(record).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(out)))
        self.end_headers()
        self.wfile.write(out)

    do_GET = do_POST = do_PUT = do_DELETE = handle_one

    def log_message(self, *args):
        pass


class FakeWebSocket(threading.Thread):
    """glint serve --ws-port: answers an upgrade with 101, then echoes bytes back."""

    def __init__(self):
        super().__init__(daemon=True)
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.port = self.listener.getsockname()[1]
        self.requests = []

    def run(self):
        while True:
            try:
                conn, _ = self.listener.accept()
            except OSError:
                return
            threading.Thread(target=self.serve, args=(conn,), daemon=True).start()

    def serve(self, conn):
        with conn:
            head = b""
            while b"\r\n\r\n" not in head:
                chunk = conn.recv(4096)
                if not chunk:
                    return
                head += chunk
            head, _, rest = head.partition(b"\r\n\r\n")
            lines = head.decode("latin-1").split("\r\n")
            headers = {k.strip().lower(): v.strip() for k, _, v in
                       (line.partition(":") for line in lines[1:])}
            self.requests.append({"line": lines[0], "headers": headers})
            conn.sendall(b"HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\n"
                         b"Connection: Upgrade\r\nSec-WebSocket-Accept: x\r\n\r\n")
            if rest:
                conn.sendall(rest)
            while True:
                chunk = conn.recv(4096)
                if not chunk:
                    return
                conn.sendall(chunk)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def raw_request(port, data, source="127.0.0.1"):
    """Sends bytes, returns (status, headers and body as text) of the answer."""
    with socket.create_connection(("127.0.0.1", port), timeout=10,
                                  source_address=(source, 0)) as s:
        s.sendall(data)
        out = b""
        while True:
            try:
                chunk = s.recv(65536)
            except socket.timeout:
                break
            if not chunk:
                break
            out += chunk
            if b"\r\n\r\n" in out:
                head, _, body = out.partition(b"\r\n\r\n")
                m = re.search(rb"content-length:\s*(\d+)", head, re.I)
                if m and len(body) >= int(m.group(1)):
                    break
    return int(out.split(b" ", 2)[1]), out.decode("latin-1")


@unittest.skipUnless(NGINX, NO_NGINX)
class NginxProxy(unittest.TestCase):
    """nginx.conf run for real, in front of a fake REST server and a fake WebSocket server."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        tmp = cls.tmp.name
        cls.rest = http.server.ThreadingHTTPServer(("127.0.0.1", 0), FakeRest)
        threading.Thread(target=cls.rest.serve_forever, daemon=True).start()
        cls.ws = FakeWebSocket()
        cls.ws.start()
        conf = read_nginx_conf()
        flags = image_serve_flags()
        ports = {int(flags["--port"][0]): cls.rest.server_address[1],
                 int(flags["--ws-port"][0]): cls.ws.port}
        cls.port = free_port()
        cls.nginx = Nginx(nginx_copy(conf, tmp, "glint", ports, "127.0.0.1:%d" % cls.port,
                                     daemon=True), tmp, cls.port)
        try:
            cls.nginx.wait_ready()
        except Exception:
            cls.tearDownClass()
            raise

    @classmethod
    def tearDownClass(cls):
        cls.nginx.stop()
        cls.rest.shutdown()
        cls.rest.server_close()
        cls.ws.listener.close()
        cls.tmp.cleanup()

    def setUp(self):
        FakeRest.seen.clear()

    def request(self, method, path, body=None, headers=None, source="127.0.0.1"):
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=10,
                                          source_address=(source, 0))
        try:
            conn.request(method, path, body=body, headers=headers or {})
            response = conn.getresponse()
            return response.status, dict(response.getheaders()), response.read()
        finally:
            conn.close()

    def access_log(self, expect):
        """The access log once it has `expect` (nginx logs after it has answered)."""
        deadline = time.time() + 10
        while True:
            with open(os.path.join(self.tmp.name, "access.log")) as f:
                log = f.read()
            if expect in log or time.time() > deadline:
                return log
            time.sleep(0.02)

    def test_static_files_go_to_rest(self):
        status, _, body = self.request("GET", "/index.html")
        self.assertEqual(status, 200)
        seen = json.loads(body)
        self.assertEqual(seen["path"], "/index.html")
        self.assertEqual(seen["headers"]["x-forwarded-for"], "127.0.0.1")
        self.assertEqual(seen["headers"]["host"], "127.0.0.1:%d" % self.port)

    def test_rest_keeps_the_token_out_of_the_log(self):
        secret = "Zm9vYmFyVGhpc0lzQVNlY3JldFRva2Vu"
        status, _, body = self.request("GET", "/api/docs/fig7-trefoil?token=" + secret,
                                       headers={"Authorization": "Bearer " + secret})
        self.assertEqual(status, 200)
        seen = json.loads(body)
        self.assertEqual(seen["path"], "/api/docs/fig7-trefoil?token=" + secret)
        self.assertEqual(seen["headers"]["authorization"], "Bearer " + secret)
        line = '"GET /api/docs/fig7-trefoil HTTP/1.1" 200'
        log = self.access_log(line)
        self.assertIn(line, log)
        self.assertNotIn(secret, log)
        with open(os.path.join(self.tmp.name, "error.log")) as f:
            self.assertNotIn(secret, f.read())

    def test_websocket_upgrade(self):
        key = base64.b64encode(os.urandom(16)).decode()
        with socket.create_connection(("127.0.0.1", self.port), timeout=10) as s:
            s.sendall(("GET /ws HTTP/1.1\r\nHost: localhost:8088\r\nUpgrade: websocket\r\n"
                       "Connection: Upgrade\r\nSec-WebSocket-Key: %s\r\n"
                       "Sec-WebSocket-Version: 13\r\nOrigin: http://localhost:8088\r\n\r\n"
                       % key).encode())
            head = b""
            while b"\r\n\r\n" not in head:
                chunk = s.recv(4096)
                self.assertTrue(chunk, head)
                head += chunk
            self.assertTrue(head.startswith(b"HTTP/1.1 101"), head)
            s.sendall(b"\x81\x05hello")  # whatever bytes: the proxy relays them as they are
            echoed = b""
            while len(echoed) < 7:
                chunk = s.recv(4096)
                self.assertTrue(chunk)
                echoed += chunk
            self.assertEqual(echoed, b"\x81\x05hello")
        upstream = self.ws.requests[-1]
        self.assertEqual(upstream["line"], "GET /ws HTTP/1.1")
        self.assertEqual(upstream["headers"]["upgrade"], "websocket")
        self.assertEqual(upstream["headers"]["connection"].lower(), "upgrade")
        self.assertEqual(upstream["headers"]["sec-websocket-key"], key)
        self.assertEqual(upstream["headers"]["origin"], "http://localhost:8088")
        self.assertEqual(upstream["headers"]["host"], "localhost:8088")
        self.assertEqual(upstream["headers"]["x-forwarded-for"], "127.0.0.1")
        self.assertEqual(FakeRest.seen, [])

    def test_chunked_body_arrives_with_a_length(self):
        body = b'{"points": [[0, 0], [1, 0], [1, 1]]}'
        chunked = b"%x\r\n%s\r\n0\r\n\r\n" % (len(body), body)
        status, answer = raw_request(self.port, b"POST /api/fit HTTP/1.1\r\nHost: x\r\n"
                                     b"Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n"
                                     + chunked)
        self.assertEqual(status, 200, answer)
        (seen,) = FakeRest.seen
        self.assertEqual(seen["headers"].get("content-length"), str(len(body)))
        self.assertNotIn("transfer-encoding", seen["headers"])
        self.assertEqual(seen["body"], len(body))

    def test_smuggling_shapes_are_refused(self):
        for extra in (b"Transfer-Encoding: chunked\r\nContent-Length: 5\r\n",
                      b"Content-Length: 5\r\nContent-Length: 5\r\n"):
            status, answer = raw_request(self.port, b"POST /api/fit HTTP/1.1\r\nHost: x\r\n"
                                         + extra + b"Connection: close\r\n\r\n0\r\n\r\n")
            self.assertEqual(status, 400, answer)
        self.assertEqual(FakeRest.seen, [])

    def test_large_body_and_headers_are_refused(self):
        status, answer = raw_request(self.port, b"POST /api/docs HTTP/1.1\r\nHost: x\r\n"
                                     b"Content-Length: %d\r\nConnection: close\r\n\r\n"
                                     % (32 * 1024 * 1024 + 1))
        self.assertEqual(status, 413, answer)
        self.assertEqual(json.loads(answer.partition("\r\n\r\n")[2])["error"]["code"], "too-large")
        status, answer = raw_request(self.port, b"GET /api/examples HTTP/1.1\r\nHost: x\r\n"
                                     b"X-Big: " + b"a" * (17 * 1024) + b"\r\n\r\n")
        self.assertEqual(status, 400, answer)
        many = b"".join(b"X-H%d: %s\r\n" % (i, b"b" * 1000) for i in range(80))  # 80k in all
        status, answer = raw_request(self.port, b"GET /api/examples HTTP/1.1\r\nHost: x\r\n"
                                     + many + b"\r\n")
        self.assertEqual(status, 400, answer)
        self.assertEqual(FakeRest.seen, [])

    def test_rest_is_rate_limited(self):
        # From another loopback address, so the other tests keep their own allowance.
        statuses = []
        for _ in range(150):
            status, headers, body = self.request("GET", "/api/examples", source="127.0.0.2")
            statuses.append(status)
            if status == 429:
                self.assertEqual(json.loads(body)["error"]["code"], "rate-limited")
                self.assertEqual(headers.get("Retry-After"), "1")
                break
        self.assertIn(429, statuses)
        self.assertGreaterEqual(statuses.count(200), 40)


if __name__ == "__main__":
    main_with_source(sys.modules[__name__])
