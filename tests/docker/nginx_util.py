"""docker/nginx.conf and docker/cluster/nginx.conf for the tests in tests/docker/: read with their
`include nginx.d/...;` snippets put in place (read_conf), parsed into a tree, rewritten into a
copy that runs on this machine (upstream host 127.0.0.1, pid, logs and temporary folders in a
temporary folder, a free listen port), and run in the foreground.

Used by test_docker_files.py (fake upstreams), test_nginx_slow_clients.py (a real
`glint serve`) and test_nginx_cluster.py (three fake nodes). The tests never install nginx:
without it, they skip with NO_NGINX.
"""
import os
import re
import shutil
import signal
import socket
import subprocess
import time

NGINX = shutil.which("nginx")
NO_NGINX = "nginx is not installed (apt-get install nginx-light): nginx.conf not run"


# ---- the file, its snippets in place -------------------------------------------------------


def main_with_source(module):
    """The scripts' entry point: --source (the repository root) into module.SOURCE, then
    unittest with the other arguments."""
    import argparse
    import sys
    import unittest
    parser = argparse.ArgumentParser()
    parser.add_argument("--source", required=True, help="the repository root")
    args, rest = parser.parse_known_args()
    module.SOURCE = os.path.abspath(args.source)
    unittest.main(module=module, argv=[sys.argv[0]] + rest, verbosity=2)


def read_conf(path, root):
    """The file's text with each `include NAME;` line replaced by NAME's text (recursively).
    nginx resolves a relative include against the folder of the nginx.conf it was given,
    /etc/nginx in the containers, where both compose files mount docker/nginx.d as
    /etc/nginx/nginx.d whichever nginx.conf they mount; so NAME is looked up under `root`
    (docker/), and the tests check those mounts. The copies the tests run are this text."""
    with open(path) as f:
        text = f.read()

    def one(m):
        indent, name = m.group(1), m.group(2)
        if any(c in name for c in "*?["):
            raise ValueError("%s: include %s: globs are not inlined" % (path, name))
        inner = read_conf(os.path.join(root, name), root).rstrip("\n").split("\n")
        lines = ["# ---- %s" % name] + inner + ["# ---- end of %s" % name]
        return "\n".join(indent + line if line.strip() else "" for line in lines)
    return re.sub(r"(?m)^([ \t]*)include\s+([^;\s]+)\s*;[ \t]*$", one, text)


# ---- the file as a tree --------------------------------------------------------------------


def nginx_parse(text):
    """nginx.conf as a tree: [(directive, [args], children or None)]."""
    tokens = re.findall(r"""#[^\n]*|'(?:\\.|[^'\\])*'|"(?:\\.|[^"\\])*"|[{};]|[^\s{};'"#]+""", text)
    tokens = [t for t in tokens if not t.startswith("#")]
    pos = 0

    def block():
        nonlocal pos
        items, words = [], []
        while pos < len(tokens):
            t = tokens[pos]
            pos += 1
            if t == ";":
                items.append((words[0], words[1:], None))
                words = []
            elif t == "{":
                children = block()
                items.append((words[0], words[1:], children))
                words = []
            elif t == "}":
                return items
            else:
                words.append(t[1:-1] if t[0] in "'\"" else t)
        return items
    return block()


def find(tree, name, *args):
    """Every directive `name` (with these first args) anywhere in the tree."""
    out = []
    for d, a, children in tree:
        if d == name and list(a[:len(args)]) == list(args):
            out.append((d, a, children))
        if children:
            out += find(children, name, *args)
    return out


def server_block(tree):
    """The one `server { ... }` block (not an upstream's `server host:port;`)."""
    (children,), = [[c] for _, _, c in find(tree, "server") if c is not None]
    return children


def directives(children, name):
    return [a for d, a, _ in children if d == name]


def seconds(value):
    units = {"ms": 0.001, "s": 1, "m": 60, "h": 3600, "d": 86400}
    m = re.fullmatch(r"(\d+)(ms|s|m|h|d)?", value)
    return int(m.group(1)) * units[m.group(2) or "s"]


# ---- a copy that runs here -----------------------------------------------------------------


def nginx_copy(conf, tmp, service, ports=None, listen=None, daemon=False):
    """conf with the upstream host `service` made 127.0.0.1 (and its ports mapped through
    `ports`), pid, logs and temporary folders inside tmp, optionally listening on `listen` and
    running in the foreground as one process."""
    def upstream(m):
        port = int(m.group(2))
        return "%s127.0.0.1:%d" % (m.group(1), (ports or {}).get(port, port))
    text = re.sub(r"(\bserver\s+)%s:(\d+)" % re.escape(service), upstream, conf)
    if listen is not None:
        text = re.sub(r"(?m)^(\s*listen\s+)[^;]+;", r"\g<1>%s;" % listen, text)
    return nginx_local(text, tmp, daemon)


def nginx_local(text, tmp, daemon=False):
    """text with its pid, logs and temporary folders inside tmp (so that nginx runs as this
    user), optionally in the foreground as one process."""
    text = re.sub(r"(?m)^(\s*pid\s+)[^;]+;", r"\g<1>%s/nginx.pid;" % tmp, text)
    text = re.sub(r"(?m)^(\s*error_log\s+)\S+", r"\g<1>%s/error.log" % tmp, text)
    text = re.sub(r"(?m)^(\s*access_log\s+)(?!off\b)\S+", r"\g<1>%s/access.log" % tmp, text)
    temp = "".join("    %s_temp_path %s/%s;\n" % (kind, tmp, kind) for kind in nginx_temp_kinds())
    text = re.sub(r"(?m)^http\s*\{\n", lambda m: m.group(0) + temp, text, count=1)
    if daemon:
        text = "daemon off;\nmaster_process off;\n" + text
    return text


def nginx_temp_kinds():
    """The temporary folders this nginx has modules for (client_body and proxy always)."""
    built = subprocess.run([NGINX, "-V"], capture_output=True, text=True).stderr
    return ["client_body", "proxy"] + [k for k in ("fastcgi", "uwsgi", "scgi")
                                       if "--without-http_%s_module" % k not in built]


def _die_with_parent():
    """In the child before exec: SIGTERM when the test process dies (a ctest timeout kills the
    script with SIGKILL, which would otherwise leave nginx holding its port)."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


class Nginx:
    """nginx in the foreground on `text` (a copy made by nginx_copy(..., daemon=True) that
    listens on 127.0.0.1:port), its files in tmp."""

    def __init__(self, text, tmp, port):
        self.tmp, self.port = tmp, port
        self.path = os.path.join(tmp, "nginx.conf")
        with open(self.path, "w") as f:
            f.write(text)
        self.proc = subprocess.Popen([NGINX, "-p", tmp, "-e", os.path.join(tmp, "startup.log"),
                                      "-c", self.path], stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, preexec_fn=_die_with_parent)

    def wait_ready(self, timeout=20):
        """Returns once the port accepts; raises RuntimeError (nginx stopped) if it does not."""
        deadline = time.time() + timeout
        while True:
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=1).close()
                return
            except OSError:
                if self.proc.poll() is not None or time.time() > deadline:
                    err = self.proc.stderr.read().decode() if self.proc.poll() is not None else ""
                    self.stop()
                    raise RuntimeError("nginx did not start: " + err)
                time.sleep(0.05)

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc.stderr.close()

    def log(self, name="access.log"):
        try:
            with open(os.path.join(self.tmp, name)) as f:
                return f.read()
        except OSError:
            return ""
