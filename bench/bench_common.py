"""What the Python benchmarks of `glint serve` share (bench/server_bench.py, bench/hostile_bench.py):
statistics, the machine and source tree a run names, CPU meters from /proc, and the writer of a
section of docs/performance.md. Standard library only."""
import math
import os
import platform
import shlex
import subprocess
import sys
import time

PERFORMANCE_HEAD = (
    "# Performance\n"
    "\n"
    "Every number on this page is written by a benchmark program, not by hand. Each section is\n"
    "owned by one benchmark, sits between its `<!-- BEGIN name -->` and `<!-- END name -->`\n"
    "markers (a run rewrites only its own), and names the machine, compiler, build type and the\n"
    "exact command that produced it. Rerun that command to refresh it.\n")


# ---- statistics and formatting ----------------------------------------------------------------

def percentile(values, q):
    """Linear interpolation between closest ranks (numpy's default), q in [0, 100]."""
    if not values:
        return float("nan")
    v = sorted(values)
    if len(v) == 1:
        return v[0]
    pos = (len(v) - 1) * q / 100.0
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)


def median(values):
    return percentile(values, 50)


def fmt(x, digits=3):
    """A number with about `digits` significant figures, as the other sections write them."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if x == 0:
        return "0"
    if abs(x) >= 10 ** digits:
        return "%.0f" % x
    decimals = max(0, digits - 1 - int(math.floor(math.log10(abs(x)))))
    return "%.*f" % (decimals, x)


def plural(n, word):
    return "%d %s%s" % (n, word, "" if n == 1 else "s")


def arc_light(t, period):
    """A world light direction sweeping -70..70 degrees of azimuth and back, 35 degrees up."""
    phase = (t / period) % 1.0
    a = math.radians(-70 + 140 * (2 * phase if phase < 0.5 else 2 - 2 * phase))
    e = math.radians(35)
    return [round(math.cos(e) * math.sin(a), 6), round(math.sin(e), 6),
            round(math.cos(e) * math.cos(a), 6)]


# ---- the machine --------------------------------------------------------------------------------

def cpu_summary():
    model, cores = "unknown CPU", 0
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name") and model == "unknown CPU":
                    model = line.split(":", 1)[1].strip()
                if line.startswith("processor"):
                    cores += 1
    except OSError:
        pass
    return model, cores or os.cpu_count() or 0


def os_summary():
    try:
        with open("/etc/os-release") as f:
            for line in f:
                if line.startswith("PRETTY_NAME="):
                    return line.split("=", 1)[1].strip().strip('"')
    except OSError:
        pass
    return platform.platform()


def loadavg():
    try:
        with open("/proc/loadavg") as f:
            return float(f.read().split()[0])
    except (OSError, ValueError, IndexError):
        return float("nan")


def git_summary(source):
    try:
        head = subprocess.run(["git", "-C", source, "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", source, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    if not head:
        return None
    return head + (" with uncommitted changes" if dirty else "")


CLK_TCK = os.sysconf("SC_CLK_TCK")


def thread_cpu(pid):
    """{tid: (name, CPU seconds)} of every thread of a process."""
    out = {}
    base = "/proc/%d/task" % pid
    try:
        tids = os.listdir(base)
    except OSError:
        return out
    for tid in tids:
        try:
            with open("%s/%s/stat" % (base, tid)) as f:
                stat = f.read()
        except OSError:
            continue
        name = stat[stat.index("(") + 1:stat.rindex(")")]
        fields = stat[stat.rindex(")") + 2:].split()
        out[int(tid)] = (name, (int(fields[11]) + int(fields[12])) / CLK_TCK)
    return out


def machine_busy():
    """CPU seconds the whole machine has been busy (all cores), from /proc/stat."""
    try:
        with open("/proc/stat") as f:
            fields = [int(x) for x in f.readline().split()[1:9]]
    except (OSError, ValueError):
        return float("nan")
    user, nice, system, _idle, _iowait, irq, softirq, steal = fields
    return (user + nice + system + irq + softirq + steal) / CLK_TCK


class CpuMeter:
    """CPU used by the server (all threads, and its llvmpipe workers), by this process and by
    everything else on the machine between start() and stop(), as a share of one core."""

    def __init__(self, pid):
        self.pid = pid

    def start(self):
        self.t0 = time.monotonic()
        self.server0 = thread_cpu(self.pid)
        self.self0 = os.times()
        self.busy0 = machine_busy()
        return self

    def stop(self):
        wall = max(1e-9, time.monotonic() - self.t0)
        server1 = thread_cpu(self.pid)
        self1 = os.times()
        busy = machine_busy() - self.busy0
        per_thread = {}
        for tid, (name, cpu) in server1.items():
            before = self.server0.get(tid, (name, 0.0))[1]
            per_thread[tid] = (name, max(0.0, cpu - before))
        total = sum(c for _, c in per_thread.values())
        llvmpipe = sum(c for n, c in per_thread.values() if n.startswith("llvmpipe"))
        others = sorted(((c, tid, n) for tid, (n, c) in per_thread.items()
                         if not n.startswith("llvmpipe")), reverse=True)
        client = (self1.user - self.self0.user) + (self1.system - self.self0.system)
        return {"wall": wall, "server": 100 * total / wall, "llvmpipe": 100 * llvmpipe / wall,
                "busiest": [(tid - self.pid, n, 100 * c / wall) for c, tid, n in others[:3]],
                "client": 100 * client / wall,
                "other": max(0.0, 100 * (busy - total - client) / wall)}


# ---- the document -------------------------------------------------------------------------------

def write_section(path, section, body):
    """Replaces the section (markers included) or appends it; the rest of the file is kept byte
    for byte (bench/bench_report.h, writeSection)."""
    begin, end = "<!-- BEGIN %s -->" % section, "<!-- END %s -->" % section
    try:
        with open(path, "rb") as f:
            doc = f.read().decode("utf-8")
    except FileNotFoundError:
        doc = ""
    if not doc.strip():
        doc = PERFORMANCE_HEAD
    section = begin + "\n" + body.rstrip("\n") + "\n" + end
    b = doc.find(begin)
    e = doc.find(end, b) if b >= 0 else -1
    if b >= 0 and e >= 0:
        doc = doc[:b] + section + doc[e + len(end):]
    else:
        doc = doc.rstrip("\n") + "\n\n" + section + "\n"
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(doc.encode("utf-8"))
    os.replace(tmp, path)


def command_line(source):
    """This run's command as typed from the repository root (paths inside it made relative)."""
    def rel(arg):
        if os.path.exists(arg) or os.path.isdir(os.path.dirname(os.path.abspath(arg))):
            full = os.path.abspath(arg)
            if full.startswith(source + os.sep):
                return os.path.relpath(full, source)
        return arg
    return shlex.join([sys.executable] + [rel(a) for a in sys.argv])


# ---- processes, data folders, images (bench/actor_bench.py) ----------------------------------

def proc_status(pid):
    """(VmRSS, VmHWM) of a process in kB, or None when it is gone."""
    try:
        with open("/proc/%d/status" % pid) as f:
            got = {}
            for line in f:
                if line.startswith(("VmRSS:", "VmHWM:")):
                    got[line.split(":")[0]] = int(line.split()[1])
        return got.get("VmRSS"), got.get("VmHWM")
    except (OSError, ValueError):
        return None


def folder_sizes(path):
    """{path relative to `path`: bytes} of every file below it (SQLite's -shm, an index in shared
    memory that is rebuilt on open, left out)."""
    out = {}
    for root, _dirs, files in os.walk(path):
        for name in files:
            if name.endswith("-shm"):
                continue
            full = os.path.join(root, name)
            try:
                out[os.path.relpath(full, path)] = os.path.getsize(full)
            except OSError:
                pass
    return out


def sqlite_checkpoint(db_path, timeout=10.0):
    """PRAGMA wal_checkpoint(TRUNCATE) on a WAL database that a running server holds open,
    from a connection of our own: (busy, log frames, checkpointed frames), busy 0 when the WAL
    was copied into the database and truncated; or the error as text."""
    import sqlite3
    try:
        con = sqlite3.connect(db_path, timeout=timeout)
        try:
            return tuple(con.execute("PRAGMA wal_checkpoint(TRUNCATE)").fetchone())
        finally:
            con.close()
    except sqlite3.Error as e:
        return "%s: %s" % (type(e).__name__, e)


def largest_blob(db_path):
    """The packed size of the largest blob in a Glint store (a whole layer, as stored: shuffled
    and zstd-compressed), or None for a store without a blobs table (servers before blobs)."""
    import sqlite3
    try:
        con = sqlite3.connect("file:%s?mode=ro" % db_path, uri=True, timeout=10.0)
        try:
            row = con.execute("SELECT max(length(data)) FROM blobs").fetchone()
            return row[0] if row and row[0] else None
        finally:
            con.close()
    except sqlite3.Error:
        return None


def photo_png(width, height, seed=16, noise_bits=2, level=6):
    """An 8-bit RGB PNG as bytes: smooth gradients (red along x, green along y, a blue wave along
    the diagonal) plus `noise_bits` of uniform noise per channel, so that it compresses about as
    badly as a photo (4000x4000 with 2 bits: about 18 MB) and is not trivially compressible
    after resizing either. Standard library only, a few seconds for 4000x4000: rows are summed
    as big integers (no carries: every byte stays below 256) and written with PNG's Sub filter,
    computed lane-wise in 16 bits."""
    import random
    import struct
    import zlib
    rng = random.Random(seed)
    w3 = 3 * width
    span = 256 - (1 << noise_bits)

    def lanes(data, high):  # each byte in the low half of a 16-bit lane (+0x100 when high)
        out = bytearray(2 * len(data))
        out[1::2] = data
        if high:
            out[0::2] = b"\1" * len(data)
        return int.from_bytes(out, "big")

    red = bytearray(w3)
    for x in range(width):
        red[3 * x] = x * span // max(1, width - 1)
    red = int.from_bytes(red, "big")
    diagonal = bytearray(3 * (width + height))
    for i in range(width + height):
        diagonal[3 * i + 2] = int((span - 1) * (0.5 + 0.5 * math.sin(i / (width / 7.0))))
    greens = {}
    noise = bytes(b & ((1 << noise_bits) - 1) for b in range(256))
    comp = zlib.compressobj(level)
    chunks = []
    for y in range(height):
        g = y * span // max(1, height - 1)
        if g not in greens:
            row = bytearray(w3)
            row[1::3] = bytes([g]) * width
            greens[g] = int.from_bytes(row, "big")
        pixels = (red + greens[g] + int.from_bytes(diagonal[3 * y:3 * y + w3], "big")
                  + int.from_bytes(rng.randbytes(w3).translate(noise), "big")).to_bytes(w3, "big")
        left = b"\0\0\0" + pixels[:-3]
        sub = (lanes(pixels, True) - lanes(left, False)).to_bytes(2 * w3, "big")[1::2]
        chunks.append(comp.compress(b"\1" + sub))
    chunks.append(comp.flush())

    def chunk(tag, data):
        body = tag + data
        return (struct.pack(">I", len(data)) + body
                + struct.pack(">I", zlib.crc32(body) & 0xffffffff))
    return (b"\x89PNG\r\n\x1a\n"
            + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", b"".join(chunks)) + chunk(b"IEND", b""))


def machine_lines():
    """What `lscpu` (its main lines), `nproc` and `free -g` say about this machine."""
    out = []

    def run(cmd):
        try:
            return subprocess.run(cmd, capture_output=True, text=True, timeout=10).stdout
        except (OSError, subprocess.SubprocessError):
            return ""
    keep = ("Architecture", "CPU(s)", "Model name", "Thread(s) per core", "Core(s) per socket",
            "Socket(s)", "CPU max MHz", "L2 cache", "L3 cache", "Hypervisor vendor")
    for line in run(["lscpu"]).splitlines():
        if line.split(":")[0].strip() in keep:
            out.append("lscpu: " + " ".join(line.split()))
    nproc = run(["nproc"]).strip()
    if nproc:
        out.append("nproc: " + nproc)
    for line in run(["free", "-g"]).splitlines():
        if line.startswith(("Mem:", "Swap:")) or line.strip().startswith("total"):
            out.append("free -g: " + " ".join(line.split()))
    return out
