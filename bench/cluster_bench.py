#!/usr/bin/python3
"""Cluster benchmark (issue 14): failover time, the PostgreSQL store against SQLite, and what one
node holds, so that an operator can size a cluster (docs/cluster.md, docs/deploy.md).

Three measures, each on a throwaway PostgreSQL server (tests/cluster/postgres_server.py: initdb
in /tmp, default settings, fsync on) and `glint serve` processes on free loopback ports:

1. failover: tests/cluster/test_cluster.py's cluster (three nodes, docker/cluster/nginx.conf in
   front, lease 3 s); one editor of one document through nginx; KILLS times, `kill -9` of the
   document's owner while ops are in flight, and the time from the kill to the first op the new
   owner acknowledges (the client reconnecting through nginx as a third-party client does,
   retrying every 100 ms). The killed node is started again each time.
2. engines: one node on SQLite (its data folder) and one node on PostgreSQL, the same binary, run
   by turns, ROUNDS each: an editor and a watcher of fig7-trefoil at 512x512, EDITS closed-loop
   edits (set-diffuse, brush strokes, sketch-fits...); op-to-ack (op sent -> its ack) and
   op-to-frame (op sent -> the editor's first frame of that version) p50 and p95.
3. capacity: one node on PostgreSQL; N documents (copies of fig7-trefoil), each with one editor
   watching its own 512x512 view and editing in a closed loop with a think time of 100 to 300 ms
   (a person working), for N = 1, 2, 4, ...: op-to-frame p95 over all of them and the node's CPU.
   The largest N whose p95 stays within 100 ms is this machine's live sessions per node. Then
   the node's memory per open document: VmRSS after 200 copies are opened (a hello each, then
   closed, no eviction) over VmRSS before.

    /usr/bin/python3 bench/cluster_bench.py --glint build/cli/glint --write docs/performance.md

--quick: 5 kills, 1 round of 30 edits, N up to 4, 50 documents (a smoke test, about 2 minutes).
"""
import argparse
import asyncio
import datetime
import json
import os
import platform
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path[:0] = [HERE, os.path.join(ROOT, "tests", "server"), os.path.join(ROOT, "tests", "cluster"),
                os.path.join(ROOT, "tests", "docker")]
import bench_common as B  # noqa: E402
import glint_server_util as U  # noqa: E402
import server_bench as S  # noqa: E402
from postgres_server import PostgresServer  # noqa: E402

SECTION = "cluster-bench"
DOC = "fig7-trefoil"
VIEW = 512
TARGET_S = 0.100
PLANS = {
    "full": {"kills": 20, "rounds": 3, "edits": 100, "sessions": [1, 2, 4, 8, 12, 16, 20, 24],
             "docs": 200,
             "session_edits": 40},
    "quick": {"kills": 5, "rounds": 1, "edits": 30, "sessions": [1, 2, 4], "docs": 50,
              "session_edits": 15},
}


def log(text):
    print(text, flush=True)


def ms(s):
    return "%.1f ms" % (1000 * s)


def p95(values):
    v = sorted(values)
    return v[min(len(v) - 1, max(0, int(round(0.95 * len(v))) - 1))]


# ---- failover ----------------------------------------------------------------------------------

def measure_failover(glint, kills):
    import test_cluster as C
    U.GLINT, U.SOURCE = glint, ROOT
    cluster = C.Cluster()
    times = []
    try:
        doc = cluster.new_doc("failover bench")

        async def go():
            client = await cluster.join(doc, "ann")
            key = client.welcome["author"]["key"]
            seq = 0
            for _ in range(kills):
                owner = None
                while owner is None:
                    owner = cluster.holder(doc)
                    await asyncio.sleep(0.05)
                for _ in range(3):
                    seq += 1
                    await C.send_op(client, seq)
                    r = await client.wait_reply(seq)
                    assert r["type"] == "ack", r
                for _ in range(3):
                    seq += 1
                    await C.send_op(client, seq)
                node = cluster.nodes[owner]
                t0 = time.monotonic()
                node.kill()
                await client.close()
                client = await cluster.join(doc, "ann", key=key)
                seq += 1
                await C.send_op(client, seq)
                r = await client.wait_reply(seq, timeout=30)
                assert r["type"] == "ack", r
                times.append(time.monotonic() - t0)
                log("    kill of %s: the new owner acknowledged after %.2f s" % (owner, times[-1]))
                node.start()
            await client.close()

        U.run_async(go(), timeout=60 + 20 * kills)
    finally:
        cluster.close()
    return {"n": len(times), "p50": statistics.median(times), "p95": p95(times),
            "max": max(times), "lease_s": C.LEASE_MS / 1000}


# ---- one node: SQLite or PostgreSQL ----------------------------------------------------------

class Node:
    """One `glint serve` on SQLite (store None) or on a fresh schema of `pg`."""

    def __init__(self, glint, pg=None, schema=None):
        self.work = tempfile.mkdtemp(prefix="glint-cluster-bench-")
        self.server = S.Server(glint, self.work)
        if pg is not None:
            pg.psql("glint", "DROP SCHEMA IF EXISTS %s CASCADE; CREATE SCHEMA %s" % (schema,
                                                                                  schema))
            self.server.extra_args = ["--store", pg.url + "?options=-csearch_path%3D" + schema,
                                      "--node-id", "bench"]
        self.server.start(timeout=120)

    def close(self):
        self.server.stop()
        shutil.rmtree(self.work, ignore_errors=True)


async def join(server, doc, token, label):
    c = await S.Client.join(server, doc, token, label)
    await c.first_frames(VIEW, VIEW)
    return c


async def edit(editor, rng, i):
    """op -> ack -> the editor's first frame of that version: (ack s, frame s)."""
    kind = S.KINDS[i % len(S.KINDS)]
    editor.seq += 1
    seq = editor.seq
    mark = len(editor.frames)
    t0 = time.monotonic()
    await editor.send({"type": "op", "seq": seq, "op": S.make_op(kind, rng, i)})
    reply = await editor.wait_for(lambda: editor.replies.get(seq), 60, "ack of %d" % seq)
    if reply["type"] != "ack":
        raise S.BenchError("op %d answered %s" % (seq, reply))
    v = reply["version"]
    f = await editor.wait_for(lambda: next((f for f in editor.frames[mark:]
                                            if f["view"] == 0 and f["version"] >= v), None),
                              60, "frame of %d" % v)
    return reply["_t"] - t0, f["t"] - t0


def measure_engine(glint, pg, engine, rnd, edits):
    node = Node(glint, pg if engine == "postgresql" else None, "engine_%d" % rnd)
    try:
        t = node.server.json("POST", "/api/docs", {"example": DOC, "name": "engines"},
                             expect=201)

        async def go():
            editor = await join(node.server, t["id"], t["edit_token"], "editor")
            watcher = await join(node.server, t["id"], t["view_token"], "watcher")
            rng = random.Random(100 + rnd)
            acks, frames = [], []
            for i in range(5 + edits):
                await asyncio.sleep(rng.uniform(0.0, 0.02))
                a, f = await edit(editor, rng, i)
                if i >= 5:
                    acks.append(a)
                    frames.append(f)
            await editor.close()
            await watcher.close()
            return acks, frames

        acks, frames = U.run_async(go(), timeout=600)
        return {"ack": acks, "frame": frames}
    finally:
        node.close()


def measure_engines(glint, pg, rounds, edits):
    got = {"sqlite": {"ack": [], "frame": []}, "postgresql": {"ack": [], "frame": []}}
    for rnd in range(rounds):
        order = ("sqlite", "postgresql") if rnd % 2 == 0 else ("postgresql", "sqlite")
        for engine in order:
            r = measure_engine(glint, pg, engine, rnd, edits)
            got[engine]["ack"] += r["ack"]
            got[engine]["frame"] += r["frame"]
            log("    round %d %s: op-to-ack p95 %s, op-to-frame p95 %s" % (
                rnd + 1, engine, ms(p95(r["ack"])), ms(p95(r["frame"]))))
    out = {}
    for engine, r in got.items():
        out[engine] = {k: {"p50": statistics.median(v), "p95": p95(v), "n": len(v)}
                       for k, v in r.items()}
    return out


# ---- capacity ------------------------------------------------------------------------------

def measure_sessions(glint, pg, counts, edits):
    node = Node(glint, pg, "capacity")
    rows = []
    try:
        docs = [node.server.json("POST", "/api/docs", {"example": DOC, "name": "s%d" % k},
                                 expect=201) for k in range(max(counts))]
        for n in counts:
            async def go(n=n):
                editors = [await join(node.server, d["id"], d["edit_token"], "e%d" % k)
                           for k, d in enumerate(docs[:n])]
                meter = B.CpuMeter(node.server.proc.pid).start()

                async def work(k, c):
                    rng = random.Random(1000 * n + k)
                    out = []
                    for i in range(5 + edits):
                        await asyncio.sleep(rng.uniform(0.1, 0.3))
                        _, f = await edit(c, rng, i)
                        if i >= 5:
                            out.append(f)
                    return out
                got = await asyncio.gather(*(work(k, c) for k, c in enumerate(editors)))
                cpu = meter.stop()
                for c in editors:
                    await c.close()
                return [x for g in got for x in g], cpu
            frames, cpu = U.run_async(go(), timeout=900)
            rows.append({"sessions": n, "p50": statistics.median(frames), "p95": p95(frames),
                         "cpu": cpu["server"]})
            log("    %d live sessions: op-to-frame p95 %s (p50 %s), server CPU %.0f%%" % (
                n, ms(rows[-1]["p95"]), ms(rows[-1]["p50"]), cpu["server"]))
            if rows[-1]["p95"] > 2 * TARGET_S:
                break
    finally:
        node.close()
    return rows


def rss_kb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def measure_documents(glint, pg, count):
    node = Node(glint, pg, "documents")
    try:
        docs = [node.server.json("POST", "/api/docs", {"example": DOC, "name": "m%d" % k},
                                 expect=201) for k in range(count)]
        time.sleep(6)
        before = rss_kb(node.server.proc.pid)

        async def go():
            for d in docs:
                c = await S.Client.join(node.server, d["id"], d["view_token"], "m")
                await c.close()
        U.run_async(go(), timeout=900)
        time.sleep(6)
        after = rss_kb(node.server.proc.pid)
        return {"docs": count, "before_kb": before, "after_kb": after,
                "per_doc_kb": (after - before) / count}
    finally:
        node.close()


# ---- report --------------------------------------------------------------------------------

def report(info, failover, engines, sessions, documents, quick):
    lines = ["## A cluster on PostgreSQL", ""]
    lines.append("Measured by `bench/cluster_bench.py%s` on %s (%s) with PostgreSQL %s from "
                 "Debian (a throwaway server, default settings, fsync on) on the same machine; "
                 "renderer %s. Every node of every measure ran on this one machine, beside "
                 "PostgreSQL and the clients: the numbers are a floor for separate machines, "
                 "not a ceiling." % (" --quick" if quick else "", info["date"], info["machine"],
                                      info["postgres"], info["renderer"]))
    lines += ["", "### Targets", "",
              "| measure | target | measured | |", "|---|---|---|---|"]
    if failover:
        lines.append("| failover, kill -9 to the first op acknowledged by the new owner, p95 over "
                     "%d kills | <= 5 s with a 3 s lease | %.2f s (p50 %.2f s, max %.2f s) | %s |" % (
                         failover["n"], failover["p95"], failover["p50"], failover["max"],
                         "met" if failover["p95"] <= 5 else "**not met**"))
    if engines:
        for k, what in (("ack", "op-to-ack"), ("frame", "op-to-frame")):
            sq, pg = engines["sqlite"][k]["p95"], engines["postgresql"][k]["p95"]
            lines.append("| %s p95, PostgreSQL over SQLite | <= 1.3x | %.2fx (%s against %s) | "
                         "%s |" % (what, pg / sq, ms(pg), ms(sq),
                                   "met" if pg / sq <= 1.3 else "**not met**"))
    if engines:
        lines += ["", "### PostgreSQL against SQLite, one node", "",
                  "An editor and a watcher of fig7-trefoil at 512 x 512, closed-loop edits, %d "
                  "rounds each, by turns:" % info["rounds"], "",
                  "| store | op-to-ack p50 | op-to-ack p95 | op-to-frame p50 | op-to-frame p95 | "
                  "edits |", "|---|---|---|---|---|---|"]
        for engine in ("sqlite", "postgresql"):
            e = engines[engine]
            lines.append("| %s | %s | %s | %s | %s | %d |" % (
                engine, ms(e["ack"]["p50"]), ms(e["ack"]["p95"]), ms(e["frame"]["p50"]),
                ms(e["frame"]["p95"]), e["ack"]["n"]))
    if sessions:
        lines += ["", "### Live sessions per node", "",
                  "N documents on one node (PostgreSQL), each with one editor watching its own "
                  "512 x 512 view and editing with 100 to 300 ms between edits:", "",
                  "| live sessions | op-to-frame p50 | op-to-frame p95 | node CPU (share of one "
                  "core) |", "|---|---|---|---|"]
        for r in sessions:
            lines.append("| %d | %s | %s | %.0f%% |" % (r["sessions"], ms(r["p50"]),
                                                        ms(r["p95"]), r["cpu"]))
        within = [r["sessions"] for r in sessions if r["p95"] <= TARGET_S]
        beyond = len(within) == len(sessions)  # the target held for every N tried
        lines += ["", "On this machine (2 cores, no GPU: llvmpipe draws on the same cores) one "
                  "node holds **%s%s** live sessions within the 100 ms op-to-frame target%s. "
                  "Frames are the cost: a node with a GPU draws them off the CPU." % (
                      "at least " if beyond and within else "",
                      max(within) if within else "no",
                      " (the most tried)" if beyond and within else "")]
    if documents:
        lines += ["", "### Open documents per node", "",
                  "%d copies of fig7-trefoil (three 128 x 128 configurations) opened once each "
                  "and left in memory: VmRSS %d MiB before, %d MiB after, **%.0f KiB per open "
                  "document**; a document nobody has open leaves memory after `--evict-after` "
                  "(60 s), so a node's memory bounds the documents open at once, not the "
                  "documents it serves." % (documents["docs"], documents["before_kb"] // 1024,
                                             documents["after_kb"] // 1024,
                                             documents["per_doc_kb"])]
    if failover:
        lines += ["", "### Sizing", "",
                  "A dead node's documents are back within a lease plus a reload (p95 %.2f s "
                  "with `--lease-ms 3000`): lower the lease only with a database that answers "
                  "renewals fast, since a node that misses renewals for a lease loses its "
                  "documents." % failover["p95"]]
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--glint", required=True)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", choices=["failover", "engines", "sessions", "documents"],
                    action="append")
    ap.add_argument("--write", metavar="MARKDOWN")
    a = ap.parse_args()
    plan = PLANS["quick" if a.quick else "full"]
    glint = os.path.abspath(a.glint)
    only = set(a.only or ["failover", "engines", "sessions", "documents"])
    # "psql (PostgreSQL) 15.18 (Debian 15.18-0+deb12u1)"
    pg_version = subprocess.run(["psql", "--version"], capture_output=True,
                                text=True).stdout.split("(PostgreSQL)")[-1].strip()
    info = {"date": datetime.date.today().isoformat(),
            "machine": "%s, %d cores" % (platform.processor() or platform.machine(),
                                         os.cpu_count()),
            "postgres": pg_version, "renderer": "llvmpipe", "rounds": plan["rounds"]}
    failover = engines = sessions = documents = None
    if "failover" in only:
        log("== failover (%d kills)" % plan["kills"])
        failover = measure_failover(glint, plan["kills"])
        log("   p50 %.2f s, p95 %.2f s" % (failover["p50"], failover["p95"]))
    work = tempfile.mkdtemp(prefix="glint-cluster-bench-pg-")
    with PostgresServer(os.path.join(work, "pg")) as pg:
        if "engines" in only:
            log("== engines (%d rounds of %d edits)" % (plan["rounds"], plan["edits"]))
            engines = measure_engines(glint, pg, plan["rounds"], plan["edits"])
        if "sessions" in only:
            log("== live sessions per node")
            sessions = measure_sessions(glint, pg, plan["sessions"], plan["session_edits"])
        if "documents" in only:
            log("== open documents per node (%d)" % plan["docs"])
            documents = measure_documents(glint, pg, plan["docs"])
            log("   %.0f KiB per open document" % documents["per_doc_kb"])
    shutil.rmtree(work, ignore_errors=True)
    body = report(info, failover, engines, sessions, documents, a.quick)
    print(body)
    if a.write:
        B.write_section(a.write, SECTION, body)


if __name__ == "__main__":
    main()
