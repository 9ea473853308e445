"""A cluster on this machine: a throwaway PostgreSQL, three `glint serve` nodes sharing it, and
docker/cluster/nginx.conf in front of them (its ports made free loopback ports), driven by
third-party clients through nginx, as docs/deploy.md's "A cluster on PostgreSQL" sets it up.

* EveryDocumentHasOneOwner: 20 documents, two editors each through nginx, both editing at once:
  every op acknowledged, each editor sees the other's, the versions consecutive; each document
  has one lease holder, and the documents spread over more than one node.
* AKilledNodesDocumentsMove: 20 times, `kill -9` the node that owns the document an editor is
  writing to, mid-edit; the editor reconnects through nginx and goes on. Afterwards the log
  holds every acknowledged op exactly once, at the version its ack said, no op twice (author
  and seq), the versions consecutive. The time from each kill to the first op acknowledged by
  the new owner is printed (docs/performance.md reads it).
* APausedOwnerIsFenced: SIGSTOP the owner of a document; another node takes it over once the
  lease runs out and acknowledges edits; SIGCONT the first: its client's next op is never
  acknowledged (refused `moved`, or the connection closed first), its client is closed with
  4011, and the log holds only the new owner's ops after the takeover.

Run by ctest (label cluster): /usr/bin/python3 test_cluster.py --glint PATH --source REPO_ROOT
Without PostgreSQL's or nginx's programs it fails, naming what is missing: CI installs both.
"""
import asyncio
import http.client
import json
import os
import random
import shutil
import signal
import statistics
import sys
import tempfile
import time
import unittest

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [HERE, os.path.join(HERE, "..", "server"), os.path.join(HERE, "..", "docker")]
import glint_server_util as util  # noqa: E402
from glint_server_util import Server, WsClient, free_port, short  # noqa: E402
from postgres_server import PostgresServer  # noqa: E402
import test_nginx_cluster as cluster_conf  # noqa: E402
from nginx_util import NGINX, Nginx, nginx_local  # noqa: E402

import websockets  # noqa: E402

NODES = ("node-1", "node-2", "node-3")
LEASE_MS = 3000


class Cluster:
    """PostgreSQL, three nodes and nginx, on free loopback ports."""

    def __init__(self):
        self.work = tempfile.mkdtemp(prefix="glint-cluster-test-")
        self.pg = PostgresServer(os.path.join(self.work, "postgres"))
        self.nodes = {}
        self.nginx = None
        try:
            self._start()
        except BaseException:
            self.close()  # setUpClass failed: no tearDownClass will
            raise

    def _start(self):
        self.pg.start()
        self.front = free_port()
        for name in NODES:
            self.nodes[name] = Server(extra_args=[
                "--store", self.pg.url, "--node-id", name,
                "--advertise-url", "http://127.0.0.1:%d/nodes/%s" % (self.front, name),
                "--lease-ms", str(LEASE_MS), "--origin", "http://127.0.0.1:%d" % self.front,
                "--evict-after", "3600"])
        # The first seeds the examples; the others start together.
        self.nodes[NODES[0]].start()
        for name in NODES[1:]:
            self.nodes[name].start()
        self.owner = self.pg.psql("glint", "SELECT value FROM settings WHERE key = 'owner-token'")
        cluster_conf.SOURCE = util.SOURCE
        text = cluster_conf.local_cluster_conf(
            {name: (s.port, s.ws_port) for name, s in self.nodes.items()}, self.front)
        nginx_dir = os.path.join(self.work, "nginx")
        os.makedirs(nginx_dir)
        self.nginx = Nginx(nginx_local(text, nginx_dir, daemon=True), nginx_dir, self.front)
        self.nginx.wait_ready()
        self.sources = 0

    def close(self):
        for s in self.nodes.values():
            if s.proc is not None and s.proc.poll() is None:
                os.kill(s.pid, signal.SIGCONT)
            s.cleanup()
        if self.nginx is not None:
            self.nginx.stop()
        self.pg.stop()
        if os.environ.get("GLINT_KEEP_TEST_DIRS") is None:
            shutil.rmtree(self.work, ignore_errors=True)

    def source(self):
        """A loopback address of its own for each client, so that nginx's per-address limits
        (docker/nginx.d) meet one client each, as they would on the internet."""
        self.sources += 1
        return "127.0.%d.%d" % (1 + self.sources // 250 % 250, 1 + self.sources % 250)

    def request(self, method, path, body=None, token=None):
        """A REST request through nginx: (status, parsed JSON)."""
        headers = {"Content-Type": "application/json"} if body is not None else {}
        if token:
            headers["Authorization"] = "Bearer " + token
        conn = http.client.HTTPConnection("127.0.0.1", self.front, timeout=30,
                                          source_address=(self.source(), 0))
        try:
            conn.request(method, path, body=json.dumps(body) if body is not None else None,
                         headers=headers)
            response = conn.getresponse()
            data = response.read()
            return response.status, json.loads(data) if data else None
        finally:
            conn.close()

    def new_doc(self, name):
        status, made = self.request("POST", "/api/docs", {"example": "default", "name": name},
                                    self.owner)
        assert status == 201, "create: %d %s" % (status, short(made))
        return made["id"]

    def ops(self, doc):
        """Every op of the log, through nginx (any node answers reads)."""
        out, since = [], 0
        while True:
            status, page = self.request("GET", "/api/docs/%s/ops?since=%d&limit=10000"
                                        % (doc, since), token=self.owner)
            assert status == 200, "ops: %d %s" % (status, short(page))
            batch = [o for o in page["ops"] if o["version"] > since]
            if not batch:
                return out
            out += batch
            since = batch[-1]["version"]

    def holders(self):
        """{document: node name} of the leases that run now."""
        rows = self.pg.psql("glint", "SELECT doc_id, holder FROM leases WHERE expires_ms > "
                                     "(extract(epoch FROM clock_timestamp()) * 1000)::bigint")
        return {line.split("|")[0]: line.split("|")[1].split("/")[0]
                for line in rows.splitlines() if "|" in line}

    def holder(self, doc):
        return self.holders().get(doc)

    async def join(self, doc, name, key=None, direct=None, timeout=30.0):
        """A client of `doc` through nginx (or straight to the node `direct`), as a third-party
        client does it: connect, hello, and on a refused connection, a 502 or `moved`, again,
        following `moved`'s location once. Returns the joined WsClient."""
        deadline = time.monotonic() + timeout
        location = None
        last = None
        while time.monotonic() < deadline:
            if direct:
                url = "ws://127.0.0.1:%d/ws/%s" % (self.nodes[direct].ws_port, doc)
            else:
                url = location or "ws://127.0.0.1:%d/ws/%s" % (self.front, doc)
            location = None
            try:
                ws = await websockets.connect(
                    url, origin="http://127.0.0.1:%d" % self.front, max_size=None,
                    ping_interval=None, compression=None, open_timeout=10, close_timeout=2,
                    local_addr=(self.source(), 0))
            except (OSError, asyncio.TimeoutError, websockets.exceptions.WebSocketException) as e:
                last = repr(e)
                await asyncio.sleep(0.1)
                continue
            client = WsClient(ws, name)
            hello = {"type": "hello", "protocol": 1, "doc": doc, "token": self.owner, "name": name}
            if key:
                hello["author_key"] = key
            try:
                await client.send(hello)
                msg = await client.wait_until(
                    lambda: client.find(lambda m: m.get("type") in ("welcome", "error"))
                    or client.closed, 20, "the answer to hello")
            except (AssertionError, websockets.exceptions.ConnectionClosed) as e:
                last = repr(e)
                await client.close()
                continue
            if isinstance(msg, dict) and msg.get("type") == "welcome":
                client.welcome = msg
                return client
            last = short(msg)
            if isinstance(msg, dict) and msg.get("code") == "moved" and not direct:
                location = msg.get("location")
            await client.close()
            await asyncio.sleep(0.05)
        raise AssertionError("%s could not join %s within %.0f s: %s" % (name, doc, timeout, last))


def background(seq):
    """The op of an editor's seq: a colour that says which seq it was."""
    return {"kind": "set-background",
            "color": [round((seq % 997) / 997, 6), round((seq // 997 % 997) / 997, 6), 0.5]}


async def send_op(client, seq):
    """Sends background(seq) as op `seq`; returns seq."""
    await client.send({"type": "op", "seq": seq, "op": background(seq)})
    return seq


class ClusterCase(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        missing = [p for p in (NGINX,) if not shutil.which(p) and not os.path.exists(p)]
        if missing:
            raise AssertionError("the cluster tests need nginx (%s)" % missing)
        cls.cluster = Cluster()

    @classmethod
    def tearDownClass(cls):
        cls.cluster.close()

    def assertLogHolds(self, doc, acked, author):
        """The log of `doc` holds each (seq, version) of `acked` by `author` once, at that
        version, with its op; no (author, seq) twice; versions 1, 2, 3, ..."""
        ops = self.cluster.ops(doc)
        self.assertEqual([o["version"] for o in ops], list(range(1, len(ops) + 1)),
                         "the versions of %s are not consecutive" % doc)
        seen = {}
        for o in ops:
            key = (o["author"], o["seq"])
            self.assertNotIn(key, seen, "%s: op %s is in the log twice" % (doc, key))
            seen[key] = o
        for seq, version in acked.items():
            entry = seen.get((author, seq))
            self.assertIsNotNone(entry, "%s: acknowledged op seq %d (version %d) is lost"
                                 % (doc, seq, version))
            self.assertEqual(entry["version"], version, "%s: seq %d moved" % (doc, seq))
            self.assertEqual(entry["op"]["color"], background(seq)["color"])
        return ops


class EveryDocumentHasOneOwner(ClusterCase):
    def test_twenty_documents_two_editors_each(self):
        docs = [self.cluster.new_doc("cluster %d" % i) for i in range(20)]

        async def edit(doc):
            a = await self.cluster.join(doc, "ann")
            b = await self.cluster.join(doc, "bob")
            acked = {}
            for round_ in range(5):
                for c in (a, b):
                    c.seq += 1
                    seq = await send_op(c, c.seq)
                    reply = await c.wait_reply(seq)
                    self.assertEqual(reply["type"], "ack", "%s: %s" % (doc, short(reply)))
                    acked[(c.welcome["author"]["id"], seq)] = reply["version"]
            # Each sees the other's ops: one owner serves both.
            for c, other in ((a, b), (b, a)):
                mine = {v for (author, _), v in acked.items()
                        if author == other.welcome["author"]["id"]}
                await c.wait_until(lambda: mine <= {m["version"] for m in c.of_type("op")}, 10,
                                   "%s to see %s's ops %s" % (c.label, other.label, sorted(mine)))
            await a.close()
            await b.close()
            return acked

        async def main():
            return await asyncio.gather(*(edit(d) for d in docs))

        results = util.run_async(main(), timeout=240)
        holders = self.cluster.holders()
        for doc, acked in zip(docs, results):
            self.assertIn(doc, holders, "%s has no owner" % doc)
            ops = self.cluster.ops(doc)
            self.assertEqual([o["version"] for o in ops], list(range(1, len(ops) + 1)))
            self.assertEqual(sorted(acked.values()), [o["version"] for o in ops])
        spread = {holders[d] for d in docs}
        print("20 documents over the nodes: %s" % {n: sum(holders[d] == n for d in docs)
                                                   for n in sorted(spread)})
        self.assertGreater(len(spread), 1, "every document went to one node")


    def test_any_node_reads_and_an_edit_is_sent_to_the_owner(self):
        doc = self.cluster.new_doc("rest")

        async def own():
            client = await self.cluster.join(doc, "ann")  # the document gets its owner
            seq = await send_op(client, 1)
            self.assertEqual((await client.wait_reply(seq))["type"], "ack")
            return client

        async def main():
            client = await own()
            owner = self.cluster.holder(doc)
            other = self.cluster.nodes[next(n for n in NODES if n != owner)]
            # Straight to a node that does not own it: reads are answered there...
            status, _, body = other.request("GET", "/api/docs/%s" % doc, token=self.cluster.owner)
            self.assertEqual(status, 200, body[:200])
            self.assertEqual(json.loads(body)["version"], 1)
            status, _, body = other.request("GET", "/api/docs/%s/ops" % doc,
                                            token=self.cluster.owner)
            self.assertEqual(status, 200, body[:200])
            self.assertEqual(len(json.loads(body)["ops"]), 1)
            # ...and an edit is sent to the owner, by the URL it advertises.
            status, headers, body = other.request(
                "POST", "/api/docs/%s/ops" % doc, {"op": background(2)}, token=self.cluster.owner)
            self.assertEqual(status, 307, body[:200])
            self.assertEqual(json.loads(body)["error"]["code"], "moved")
            self.assertEqual(headers["location"], "http://127.0.0.1:%d/nodes/%s/api/docs/%s/ops"
                             % (self.cluster.front, owner, doc))
            self.assertEqual(self.cluster.holder(doc), owner, "a read or a refused edit moved it")
            # Through nginx the edit reaches the owner.
            status, answer = self.cluster.request("POST", "/api/docs/%s/ops" % doc,
                                                  {"op": background(3)}, self.cluster.owner)
            self.assertEqual(status, 200, short(answer))
            self.assertEqual(answer["version"], 2)
            self.assertEqual((await client.wait_type("op"))["version"], 2)
            await client.close()

        util.run_async(main(), timeout=60)


class AKilledNodesDocumentsMove(ClusterCase):
    KILLS = 20

    def test_kill_minus_nine_twenty_times(self):
        doc = self.cluster.new_doc("failover")
        failovers = []

        async def main():
            client = await self.cluster.join(doc, "ann")
            key = client.welcome["author"]["key"]
            author = client.welcome["author"]["id"]
            acked = {}
            seq = 0
            for kill in range(self.KILLS):
                # Edits go on while the owner dies: a few acknowledged first, then the kill in
                # the middle of the stream.
                owner = None
                while owner is None:
                    owner = self.cluster.holder(doc)
                    await asyncio.sleep(0.05)
                for _ in range(3):
                    seq += 1
                    await send_op(client, seq)
                    reply = await client.wait_reply(seq)
                    self.assertEqual(reply["type"], "ack", short(reply))
                    acked[seq] = reply["version"]
                for _ in range(5):  # in flight when the node dies; answered or not
                    seq += 1
                    await send_op(client, seq)
                node = self.cluster.nodes[owner]
                killed_at = time.monotonic()
                node.kill()
                # What came back before the kill counts; what did not is unknown to the client
                # (it may be committed), and the client does not send it again.
                for m in list(client.messages):
                    if m.get("type") == "ack":
                        acked[m["seq"]] = m["version"]
                await client.close()
                client = await self.cluster.join(doc, "ann", key=key)
                seq += 1
                await send_op(client, seq)
                reply = await client.wait_reply(seq, timeout=30)
                self.assertEqual(reply["type"], "ack", short(reply))
                acked[seq] = reply["version"]
                failovers.append(time.monotonic() - killed_at)
                new_owner = self.cluster.holder(doc)
                self.assertNotEqual(new_owner, owner, "kill %d: the dead node still holds it"
                                    % kill)
                node.start()  # back in the ring, as a supervisor would
            await client.close()
            return author, acked

        author, acked = util.run_async(main(), timeout=480)
        ops = self.assertLogHolds(doc, acked, author)
        self.assertGreaterEqual(len(ops), len(acked))
        failovers.sort()
        p50 = statistics.median(failovers)
        p95 = failovers[min(len(failovers) - 1, int(round(0.95 * len(failovers))) - 1)]
        print("failover over %d kills (kill -9 to the first op acknowledged by the new owner, "
              "lease %d ms): p50 %.2f s, p95 %.2f s, max %.2f s"
              % (len(failovers), LEASE_MS, p50, p95, failovers[-1]))
        print("FAILOVER_SECONDS " + json.dumps([round(f, 3) for f in failovers]))


class APausedOwnerIsFenced(ClusterCase):
    def test_sigstop_then_sigcont(self):
        doc = self.cluster.new_doc("paused")

        async def main():
            ann = await self.cluster.join(doc, "ann")
            seq = await send_op(ann, 1)
            self.assertEqual((await ann.wait_reply(seq))["type"], "ack")
            owner = self.cluster.holder(doc)
            other = next(n for n in NODES if n != owner)
            paused = self.cluster.nodes[owner]
            os.kill(paused.pid, signal.SIGSTOP)
            try:
                # Another node takes it once the lease runs out (nginx would send a new client
                # to the paused node, which accepts connections and answers nothing).
                started = time.monotonic()
                bob = await self.cluster.join(doc, "bob", direct=other)
                took = time.monotonic() - started
                self.assertGreaterEqual(bob.welcome["version"], 1)
                bob_acked = {}
                for s in range(2, 6):
                    q = await send_op(bob, s)
                    r = await bob.wait_reply(q)
                    self.assertEqual(r["type"], "ack", short(r))
                    bob_acked[q] = r["version"]
                self.assertEqual(self.cluster.holder(doc), other)
                # Ann's op waits in the paused node's socket: when it wakes, its I/O thread and
                # its lease keeper race, and whichever wins, the op must never be acknowledged
                # (the commit is fenced, or the document is let go first).
                start = len(ann.messages)
                q = await send_op(ann, 100)
                await asyncio.sleep(0.2)
            finally:
                os.kill(paused.pid, signal.SIGCONT)
            try:
                reply = await ann.wait_until(
                    lambda: ann.find(lambda m: m.get("type") in ("ack", "reject")
                                     and m.get("seq") == q, start) or ann.closed,
                    20, "the answer to the op after SIGCONT")
            except websockets.exceptions.ConnectionClosed:
                reply = True
            if isinstance(reply, dict):
                self.assertEqual(reply["type"], "reject", short(reply))
                self.assertEqual(reply["code"], "moved")
            self.assertEqual(await ann.wait_closed(10), 4011)
            moved = ann.find(lambda m: m.get("type") == "error" and m.get("code") == "moved",
                             start)
            self.assertIsNotNone(moved, "ann was not told the document moved")
            self.assertTrue(paused.alive(), "the paused node died:\n" + paused.log_tail())
            # She reconnects through nginx and lands where the document is now.
            ann2 = await self.cluster.join(doc, "ann", key=ann.welcome["author"]["key"])
            self.assertEqual(ann2.welcome["version"], 1 + len(bob_acked))
            await ann2.close()
            await bob.close()
            return took, bob.welcome["author"]["id"], bob_acked

        took, bob, bob_acked = util.run_async(main(), timeout=120)
        ops = self.assertLogHolds(doc, bob_acked, bob)
        self.assertEqual(len(ops), 1 + len(bob_acked))
        self.assertNotIn(background(100)["color"], [o["op"].get("color") for o in ops],
                         "the paused owner's op after SIGCONT is in the log")
        print("takeover of a paused owner's document: %.2f s (lease %d ms)" % (took, LEASE_MS))
        self.assertLess(took, LEASE_MS / 1000 + 3)


if __name__ == "__main__":
    util.main()
