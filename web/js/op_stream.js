// Live direct manipulation (docs/protocol.md, "Drags"): the ops of one pointer drag (a control
// point, a tangent handle, the wheel's scale, a gradient's handle, a key in the light widget)
// stream to the server while it lasts, so the views' frames follow the pointer, and go as one
// undo step. At most one op of the drag is in flight:
// the newest pointer position replaces the one waiting, so the server never falls behind, and
// ops go at most every MIN_INTERVAL_MS (well under the server's ops per second). The page draws
// the handle from its own copy at once; it never waits for an ack to move it.

/** Ops of a drag go at most this often (ms): 50 a second, half the server's default rate. */
export const MIN_INTERVAL_MS = 20;

const pageTag = Math.random().toString(36).slice(2, 10);
let dragCount = 0;

/** A new drag id: this page's random tag and a counter (docs/protocol.md: 1 to 64 of A-Z a-z 0-9 _ -). */
export function newDragId() { return `d-${pageTag}-${++dragCount}`; }

export class OpStream {
  /** One drag. `send(op, drag)` sends one op and returns the promise of its ack. */
  constructor(send, { minInterval = MIN_INTERVAL_MS } = {}) {
    this.send = send;
    this.minInterval = minInterval;
    this.id = newDragId();
    this.make = null;      // builds the newest op when its turn comes (null: none waits)
    this.inFlight = false;
    this.lastSent = -Infinity;
    this.timer = null;
    this.sent = 0;
    this.settled = [];     // resolvers of end()
  }

  /**
   * The drag moved: `make()` builds the op for where it is now. It is called when the op's turn
   * comes, so a newer push before that replaces this one.
   */
  push(make) {
    this.make = make;
    this.pump();
  }

  /** Ends the drag once what waits is sent; resolves when its last op is answered. */
  end() {
    return new Promise((resolve) => {
      this.settled.push(resolve);
      this.finishIfIdle();
    });
  }

  pump() {
    if (this.inFlight || this.timer || !this.make) return;
    const wait = this.lastSent + this.minInterval - performance.now();
    if (wait > 0) { this.timer = setTimeout(() => { this.timer = null; this.pump(); }, wait); return; }
    const op = this.make();
    this.make = null;
    if (!op) { this.finishIfIdle(); return; }
    this.inFlight = true;
    this.lastSent = performance.now();
    this.sent += 1;
    const answered = () => { this.inFlight = false; this.pump(); this.finishIfIdle(); };
    this.send(op, this.id).then(answered, answered);
  }

  finishIfIdle() {
    if (this.inFlight || this.timer || this.make || !this.settled.length) return;
    const resolvers = this.settled;
    this.settled = [];
    for (const r of resolvers) r();
  }
}
