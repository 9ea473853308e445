#!/usr/bin/env python3
"""A throwaway PostgreSQL server for the tests: initdb in a folder, started on a free loopback
port, stopped and deleted afterwards.

PostgreSQL refuses to run as root, and CI runs as root: then the server runs as an unprivileged
system user (`glint-pg`, made when missing), and its files go to a folder of its own under /tmp
named after the folder asked for (the build folder may sit under a path that user cannot enter,
such as /root or a mktemp folder). Trust authentication on loopback only; the database is
`glint`, its owner the role `glint`.

As a module: `with PostgresServer(folder) as pg: pg.url`. As a program (a CTest fixture):
    postgres_server.py start --dir D --url-file F   # F gets the URL
    postgres_server.py stop --dir D
"""
import argparse
import glob
import hashlib
import os
import pwd
import shutil
import socket
import subprocess
import sys
import time

USER = "glint-pg"


def _bin(name):
    found = sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}"))
    if not found:
        raise RuntimeError(f"PostgreSQL's {name} is not installed (Debian: postgresql-15)")
    return found[-1]


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _as_user():
    """The command prefix that runs a program as the server's user, and that user's uid/gid."""
    if os.geteuid() != 0:
        return [], os.getuid(), os.getgid()
    try:
        pw = pwd.getpwnam(USER)
    except KeyError:
        subprocess.run(["useradd", "--system", "--no-create-home", "--shell", "/usr/sbin/nologin",
                        USER], check=True)
        pw = pwd.getpwnam(USER)
    return ["runuser", "-u", USER, "--"], pw.pw_uid, pw.pw_gid


class PostgresServer:
    def __init__(self, folder, port=None):
        self.folder = os.path.abspath(folder)
        self.prefix, self.uid, self.gid = _as_user()
        if os.geteuid() == 0:
            self.folder = os.path.join(
                "/tmp", "glint-pg-" + hashlib.sha1(self.folder.encode()).hexdigest()[:12])
        self.port = port or _free_port()
        self.data = os.path.join(self.folder, "data")
        self.socket_dir = os.path.join(self.folder, "socket")
        self.url = f"postgresql://glint@127.0.0.1:{self.port}/glint"

    def _run(self, args, **kw):
        """Runs a PostgreSQL program as the server's user, from the server's folder (the caller's
        may be one that user cannot enter: psql would say so on stderr); its stdout alone is
        the answer, stderr goes into the error when it fails."""
        r = subprocess.run(self.prefix + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True, cwd=self.folder, **kw)
        if r.returncode != 0:
            raise RuntimeError("%s failed (%d): %s%s" % (" ".join(args[:2]), r.returncode,
                                                         r.stdout, r.stderr))
        return r

    def start(self):
        os.makedirs(self.socket_dir, exist_ok=True)
        for path in (self.folder, self.socket_dir):
            os.chown(path, self.uid, self.gid)
        if not os.path.exists(os.path.join(self.data, "PG_VERSION")):
            self._run([_bin("initdb"), "-D", self.data, "-U", "glint", "-A", "trust", "-E", "UTF8",
                       "--locale=C.UTF-8", "--no-sync"])
        self._run([_bin("pg_ctl"), "-D", self.data, "-w", "-t", "60", "-l",
                   os.path.join(self.folder, "server.log"), "-o",
                   f"-p {self.port} -k {self.socket_dir} -c listen_addresses=127.0.0.1 "
                   "-c max_connections=200 -c shared_buffers=64MB", "start"])
        deadline = time.time() + 30
        while True:
            r = subprocess.run(self.prefix + [_bin("psql"), "-h", "127.0.0.1", "-p",
                                              str(self.port), "-U", "glint", "-d", "postgres",
                                              "-Atc", "SELECT 1"],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               cwd=self.folder)
            if r.returncode == 0:
                break
            if time.time() > deadline:
                raise RuntimeError("PostgreSQL did not answer: " + r.stdout)
            time.sleep(0.2)
        if self.psql("postgres", "SELECT count(*) FROM pg_database WHERE datname = 'glint'") == "0":
            self.psql("postgres", "CREATE DATABASE glint")
        assert self.psql("glint", "SELECT 1") == "1", "the database glint is not there"
        return self

    def psql(self, database, sql):
        """Runs SQL, returns psql's unaligned output."""
        r = self._run([_bin("psql"), "-h", "127.0.0.1", "-p", str(self.port), "-U", "glint",
                       "-d", database, "-v", "ON_ERROR_STOP=1", "-Atc", sql])
        return r.stdout.strip()

    def stop(self, remove=True):
        if os.path.exists(os.path.join(self.data, "postmaster.pid")):
            subprocess.run(self.prefix + [_bin("pg_ctl"), "-D", self.data, "-m", "immediate",
                                          "-w", "stop"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd="/")
        if remove:
            shutil.rmtree(self.folder, ignore_errors=True)

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop(remove=os.environ.get("GLINT_KEEP_TEST_DIRS") is None)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("action", choices=["start", "stop"])
    ap.add_argument("--dir", required=True)
    ap.add_argument("--url-file")
    a = ap.parse_args()
    if a.action == "start":
        PostgresServer(a.dir).stop()  # whatever a killed run left
        pg = PostgresServer(a.dir).start()
        if a.url_file:
            with open(a.url_file, "w") as f:
                f.write(pg.url + "\n")
        print(pg.url)
    else:
        PostgresServer(a.dir).stop()
        if a.url_file and os.path.exists(a.url_file):
            os.remove(a.url_file)


if __name__ == "__main__":
    sys.exit(main())
