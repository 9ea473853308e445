"""glint serve: durability (docs/protocol.md, "The server": "a kill -9 loses no acknowledged op";
"An op is acknowledged only after it is committed to SQLite").

- kill -9 while two clients send ops; after a restart on the same data folder every acked op is
  in the op log exactly once, versions are consecutive, the stored document is the replay of
  the log, and SQLite's integrity check passes.
- A clean stop (SIGTERM) and restart keeps every document, token and version identical.
"""
import asyncio
import glob
import os
import shutil
import sqlite3
import sys
import tempfile

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import glint_server_util as U  # noqa: E402

DOC = "fig10-colours"  # 3 configurations, 48 control points


def integrity(db_path, copy=True):
    """PRAGMA integrity_check of a database file. With `copy`, on a copy of it and its -wal and
    -shm files (the original is left as the server left it); otherwise read-only in place."""
    if copy:
        tmp = tempfile.mkdtemp(prefix="glint-db-")
        try:
            for path in glob.glob(db_path + "*"):
                shutil.copy2(path, tmp)
            conn = sqlite3.connect(os.path.join(tmp, os.path.basename(db_path)))
            try:
                return [r[0] for r in conn.execute("PRAGMA integrity_check")]
            finally:
                conn.close()
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    try:
        conn = sqlite3.connect("file:%s?mode=ro" % db_path, uri=True)
        try:
            return [r[0] for r in conn.execute("PRAGMA integrity_check")]
        finally:
            conn.close()
    except sqlite3.OperationalError as e:  # a WAL database without its -shm: check a copy
        print("note: read-only open of %s failed (%s); checking a copy" % (db_path, e),
              file=sys.stderr)
        return integrity(db_path, copy=True)


class Crash(U.ServerCase):

    def setUp(self):
        self.server = self.start_server()

    def tearDown(self):
        self.server.cleanup()

    def check_databases(self, copy):
        dbs = self.server.db_files()
        self.assertTrue(dbs, "no *.db / *.sqlite file under %s: %s" % (
            self.server.data, sorted(os.listdir(self.server.data))))
        for db in dbs:
            self.assertEqual(integrity(db, copy), ["ok"], "PRAGMA integrity_check of %s" % db)

    def test_kill_9_loses_no_acked_op(self):
        s = self.server
        entry = s.docs()[DOC]
        clients, welcome = U.run_async(self._edit_and_kill(entry["edit_token"]), timeout=120)
        self.assertFalse(s.alive())
        self.check_databases(copy=True)
        s.port, s.ws_port = U.free_port(), U.free_port()
        s.start()
        v0 = welcome["version"]
        stored_ops = s.all_ops(DOC, since=v0)
        versions = [o["version"] for o in stored_ops]
        self.assertEqual(versions, list(range(v0 + 1, v0 + 1 + len(versions))),
                         "op log versions after %d are not consecutive: %s" % (v0, versions[:50]))
        by_version = {o["version"]: o for o in stored_ops}
        total_acks = sum(len(c["acks"]) for c in clients)
        self.assertGreater(total_acks, 50, "too few acks before the kill to mean anything")

        def author_of(o):
            # The log names the author by id (undo keys on it) and by display name.
            return [c for c in clients if o.get("name") == c["name"]]

        for c in clients:
            for seq, version in c["acks"]:
                op = c["sent"][seq]
                o = by_version.get(version)
                self.assertIsNotNone(o, "%s's op seq %d was acked as version %d but the log "
                                     "after restart ends at %s" % (c["name"], seq, version,
                                                                   versions[-1:]))
                what = "log entry of version %d (acked to %s seq %d): %s" % (
                    version, c["name"], seq, U.short(o, 400))
                self.assertEqual(o["seq"], seq, what)
                self.assertEqual(author_of(o), [c], what)
                self.assertEqual(o["kind"], "op", what)  # op, undo or redo
                self.assertEqual(o["op"]["kind"], op["kind"], what)
                self.assertTrue(U.subset_match(op, o["op"]), "stored op differs from the one "
                                "sent %s: %s" % (U.short(op, 300), what))
                same = [x for x in stored_ops if x["seq"] == seq and author_of(x) == [c]]
                self.assertEqual(len(same), 1, "%s seq %d is in the log %d times"
                                 % (c["name"], seq, len(same)))
        # Ops in the log that were never acked (in flight at the kill) must still be ours.
        for o in stored_ops:
            owners = author_of(o)
            self.assertEqual(len(owners), 1, "log entry by an unknown author: %s" % U.short(o))
            self.assertIn(o["seq"], owners[0]["sent"], "log entry with a seq never sent: %s"
                          % U.short(o))
            self.assertTrue(U.subset_match(owners[0]["sent"][o["seq"]], o["op"]), U.short(o))
        print("\nkill -9 after %d acks; %d ops sent; %d in the log after the restart"
              % (total_acks, sum(len(c["sent"]) for c in clients), len(stored_ops)),
              file=sys.stderr)
        # The stored document is the replay of the log.
        got = s.document(DOC)
        self.assertEqual(got["version"], v0 + len(stored_ops))
        replay = U.glint_apply(welcome["document"], [o["op"] for o in stored_ops])
        self.assertEqual(U.json_diff(replay, got["document"]), [],
                         "welcome document + logged ops (glint apply) vs GET /api/docs/%s" % DOC)
        # Editing goes on after the restart, from the next version.
        _, answer = s.json("POST", "/api/docs/%s/ops" % DOC, token=entry["edit_token"],
                           body={"op": {"kind": "set-diffuse", "color": [0.2, 0.3, 0.4]}},
                           expect=200)
        self.assertEqual(answer["version"], got["version"] + 1, answer)
        self.assertEqual(s.stop(), 0, "exit status after SIGTERM")
        self.check_databases(copy=False)

    async def _edit_and_kill(self, token):
        s = self.server
        clients = [await U.WsClient.join(s, DOC, token, name) for name in ("crash-a", "crash-b")]
        welcome = clients[0].welcome
        gens = {c: U.OpGen(10 + i, 3, 48) for i, c in enumerate(clients)}
        sent = {c.label: {} for c in clients}
        window = 4
        killed = asyncio.Event()

        async def editor(c):
            while not killed.is_set() and not c.closed:
                try:
                    await c.wait_until(lambda: c.closed or killed.is_set()
                                       or len(sent[c.label]) - len(c.replies) < window, 30, "a slot")
                except AssertionError:
                    return
                if c.closed or killed.is_set():
                    return
                op = gens[c].op()
                seq = c.seq + 1
                sent[c.label][seq] = op
                try:
                    await c.send_op(op)
                except Exception:
                    return

        async def killer():
            await clients[0].wait_until(
                lambda: sum(len(c.replies) for c in clients) >= 150, 60, "150 acks")
            s.proc.kill()  # kill -9 while both clients have ops in flight
            killed.set()
            s.proc.wait(10)

        await asyncio.gather(killer(), *(editor(c) for c in clients))
        for c in clients:
            await c.wait_closed(10)
        out = []
        for c in clients:
            rejects = [U.strip(m) for m in c.replies.values() if m["type"] == "reject"]
            self.assertEqual(rejects, [], "%s's ops were rejected" % c.label)
            out.append({"name": c.label, "id": c.id, "sent": sent[c.label],
                        "acks": [(seq, m["version"]) for seq, m in sorted(c.replies.items())]})
        return out, welcome

    def test_clean_restart_keeps_documents(self):
        s = self.server
        # Some edits first, over REST and the WebSocket.
        entry = s.docs()["default"]
        _, answer = s.json("POST", "/api/docs/default/ops", token=entry["edit_token"], expect=200,
                           body={"ops": [{"kind": "scale-curve", "config": 0, "factor": 0.9},
                                         {"kind": "rename-configuration", "config": 0,
                                          "name": "renamed"}], "author": "rest-test"})
        self.assertEqual(len(answer["versions"]), 2, answer)
        created = s.new_doc("fig9-smiley", name="restart copy")
        before_list = s.docs()
        before = {d: s.document(d) for d in before_list}
        before_ops = {d: s.all_ops(d) for d in before_list}
        owner = s.owner_token
        code = s.stop()
        self.assertEqual(code, 0, "exit status after SIGTERM; log:\n" + s.log_tail())
        self.check_databases(copy=False)
        s.start()
        self.assertEqual(s.owner_token, owner)
        after_list = s.docs()
        self.assertEqual(sorted(after_list), sorted(before_list))
        self.assertIn(created["id"], after_list)
        for d in before_list:
            for key in ("name", "version", "edit_token", "view_token"):
                self.assertEqual(after_list[d][key], before_list[d][key], "%s %s" % (d, key))
            after = s.document(d)
            self.assertEqual(after["version"], before[d]["version"], d)
            self.assertEqual(U.json_diff(after["document"], before[d]["document"]), [],
                             "document %s changed across a clean restart" % d)
            self.assertEqual(s.all_ops(d), before_ops[d], "op log of %s changed" % d)
        # The seeded examples are not created a second time.
        self.assertEqual(len(after_list), len(U.EXAMPLE_IDS) + 1, sorted(after_list))


if __name__ == "__main__":
    U.main()
