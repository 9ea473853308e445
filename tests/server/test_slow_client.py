"""glint serve: a client that never reads its socket (docs/protocol.md, "WebSocket": at most one
frame in flight per view per connection; error too-slow / close 4008).

A raw-socket client asks for 1024 x 1024 frames of both views and then never reads, with a tiny
receive buffer, while another client edits and drags the light: the active client's op -> ack
latency stays close to what it is without the slow client, its own frames keep coming, and the
server's memory does not grow without bound.
"""
import asyncio
import json
import math
import os
import statistics
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import glint_server_util as U  # noqa: E402

DOC = "fig7-trefoil"
BASELINE_S = 6.0
SLOW_S = 20.0


class SlowClient(U.SharedServerCase):
    server_args = ("--ops-per-second", "1000")

    def test_slow_reader_does_not_hurt_others(self):
        U.run_async(self._go(), timeout=150)

    async def edit(self, c, seconds, rss=None):
        """Edits and drags the light for `seconds`; returns the op -> ack latencies in ms."""
        latencies = []
        t_end = time.monotonic() + seconds
        i = 0
        next_rss = 0
        while time.monotonic() < t_end:
            i += 1
            angle = 0.1 * i
            light = [round(math.cos(angle), 4), round(math.sin(angle), 4), 1.0]
            await c.send({"type": "view", "views": ["model", "plane"], "width": 64, "height": 64,
                          "light": light})
            for op in ({"kind": "set-lights", "lights": [{"direction": light, "color": [1, 1, 1]}]},
                       c.gen.op("brush-stroke")):
                t0 = time.monotonic()
                seq = await c.send_op(op)
                reply = await c.wait_reply(seq, timeout=30)
                latencies.append((time.monotonic() - t0) * 1000)
                self.assertEqual(reply["type"], "ack", U.short(U.strip(reply)))
            if rss is not None and time.monotonic() >= next_rss:
                rss.append(self.server.rss_kb())
                next_rss = time.monotonic() + 0.5
            await asyncio.sleep(0.02)
        return latencies

    async def _go(self):
        s = self.server
        entry = self.docs[DOC]
        active = await U.WsClient.join(s, DOC, entry["edit_token"], "active")
        active.gen = U.OpGen(3, 3, 60)
        base = await self.edit(active, BASELINE_S)

        sock, _ = U.raw_ws_connect(s, rcvbuf=4096)
        try:
            sock.sendall(U.ws_frame(json.dumps({"type": "hello", "protocol": 1, "doc": DOC,
                                                "token": entry["view_token"], "name": "slow"})))
            sock.sendall(U.ws_frame(json.dumps({"type": "view", "views": ["model", "plane"],
                                                "width": 1024, "height": 1024})))
            await asyncio.sleep(1.0)
            rss = [s.rss_kb()]
            frames_before = len(active.frames)
            t_slow = time.monotonic()
            slow = await self.edit(active, SLOW_S, rss)
            rss.append(s.rss_kb())
            # The active client's own frames kept coming in the last seconds.
            late = [f for f in active.frames[frames_before:] if f["t"] > t_slow + SLOW_S - 5]
            self.assertTrue(late, "the active client got no frame in the last 5 s with the slow "
                            "client connected (%d frames in the whole slow phase)"
                            % (len(active.frames) - frames_before))
            # What the slow client was sent (for the log; the spec allows closing it, 4008).
            frames = U.read_ws_frames(sock, timeout=3)
            texts = [p[:120] for op, p in frames if op == 1]
            print("\nthe slow client had %d frames waiting: %d binary, text %s, close code %s"
                  % (len(frames), sum(1 for op, _ in frames if op == 2), texts[:3],
                     U.close_code_of(frames)), file=sys.stderr)
        finally:
            sock.close()
        mb, ms = statistics.median(base), statistics.median(slow)
        p90 = sorted(slow)[int(0.9 * len(slow))]
        print("\nop->ack latency: median %.2f ms alone (%d ops), %.2f ms with the slow client "
              "(%d ops, p90 %.2f ms); RSS %d -> max %d MB" % (
                  mb, len(base), ms, len(slow), p90, rss[0] // 1024, max(rss) // 1024),
              file=sys.stderr)
        floor = max(mb, 2.0)  # below 2 ms the ratio is noise
        self.assertLess(ms, 3 * floor, "median op->ack latency %.2f ms with a client that does not "
                        "read, %.2f ms without" % (ms, mb))
        self.assertLess(max(rss) - rss[0], 300 * 1024, "RSS grew from %d to %d MB while a client "
                        "did not read its frames: samples %s" % (
                            rss[0] // 1024, max(rss) // 1024, [r // 1024 for r in rss]))
        self.assertTrue(s.alive())
        t0 = time.monotonic()
        await active.ping()
        self.assertLess(time.monotonic() - t0, 2.0)
        await active.close()


if __name__ == "__main__":
    U.main()
