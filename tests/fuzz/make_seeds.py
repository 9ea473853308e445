#!/usr/bin/env python3
"""Writes the seed corpora and dictionaries of the libFuzzer targets (tests/fuzz/*.cpp).

The JSON seeds come from the specification: every ```json document, ```json op and ```json
recipe block of docs/protocol.md (the same blocks tests/protocol/docs_examples_test.cpp decodes)
and the recipes of examples/. The rest are made here: client messages of every type, REST
requests for every route of server/openapi.json, small PNGs (written with zlib; JPEG, WebP and
OpenEXR ones too when oiiotool is installed) and small OBJ files. Nothing generated is committed;
crashes found are, in tests/fuzz/regressions/<target>/.

Usage: make_seeds.py --source REPO --out DIR   (DIR/<target>/ and DIR/<target>.dict)
"""
import argparse
import hashlib
import json
import os
import shutil
import struct
import subprocess
import tempfile
import zlib

TARGETS = ["fuzz_document", "fuzz_op", "fuzz_client_message", "fuzz_image", "fuzz_obj", "fuzz_rest"]


def doc_blocks(markdown):
    """(tag, text) of the ```json op|document|recipe blocks, as docs_examples_test.cpp reads them."""
    out, tag, text, other = [], None, [], False
    for line in markdown.splitlines():
        if tag is not None:
            if line.startswith("```"):
                out.append((tag, "\n".join(text) + "\n"))
                tag, text = None, []
            else:
                text.append(line)
        elif other:
            if line == "```":
                other = False
        elif line.startswith("```"):
            info = line[3:]
            if info in ("json op", "json document", "json recipe"):
                tag = info[5:]
            else:
                other = True
    return out


class Corpus:
    def __init__(self, out):
        self.out = out
        self.counts = {}
        self.words = {t: set() for t in TARGETS}

    def add(self, target, data, name=""):
        if isinstance(data, str):
            data = data.encode()
        digest = hashlib.sha1(data).hexdigest()[:16]
        folder = os.path.join(self.out, target)
        os.makedirs(folder, exist_ok=True)
        with open(os.path.join(folder, (name + "-" if name else "") + digest), "wb") as f:
            f.write(data)
        self.counts[target] = self.counts.get(target, 0) + 1

    def json_words(self, target, value):
        """Every key and string value of a JSON value, for the target's dictionary."""
        if isinstance(value, dict):
            for k, v in value.items():
                self.words[target].add(json.dumps(k))
                self.json_words(target, v)
        elif isinstance(value, list):
            for v in value:
                self.json_words(target, v)
        elif isinstance(value, str) and len(value) <= 40:
            self.words[target].add(json.dumps(value))

    def write_dicts(self):
        for target, words in self.words.items():
            with open(os.path.join(self.out, target + ".dict"), "w") as f:
                for w in sorted(words):
                    # libFuzzer's dictionary syntax: a quoted string with \\, \" and \xNN escapes.
                    esc = "".join(
                        "\\\\" if c == "\\" else '\\"' if c == '"' else
                        c if 32 <= ord(c) < 127 else "".join("\\x%02x" % b for b in c.encode())
                        for c in w)
                    f.write('"%s"\n' % esc)


# ---- PNG, by hand -------------------------------------------------------------------------------

def png_chunk(kind, data):
    body = kind + data
    return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)


def png(width, height, colour_type, depth, rows, extra=b""):
    """rows: the raw scanlines without filter bytes."""
    ihdr = struct.pack(">IIBBBBB", width, height, depth, colour_type, 0, 0, 0)
    raw = b"".join(b"\x00" + r for r in rows)
    return (b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) + extra +
            png_chunk(b"IDAT", zlib.compress(raw, 9)) + png_chunk(b"IEND", b""))


def png_seeds():
    out = {}
    out["rgba8"] = png(3, 2, 6, 8, [bytes([255, 0, 0, 255, 0, 255, 0, 128, 0, 0, 255, 0])] * 2)
    out["rgb8"] = png(2, 2, 2, 8, [bytes([10, 20, 30, 200, 100, 50])] * 2)
    out["grey8"] = png(4, 1, 0, 8, [bytes([0, 85, 170, 255])])
    out["grey16"] = png(2, 2, 0, 16, [bytes([0, 0, 255, 255])] * 2)
    out["grey-alpha8"] = png(2, 1, 4, 8, [bytes([128, 255, 64, 0])])
    out["palette"] = png(2, 2, 3, 8, [bytes([0, 1]), bytes([1, 0])],
                         png_chunk(b"PLTE", bytes([255, 0, 0, 0, 0, 255])) +
                         png_chunk(b"tRNS", bytes([255, 128])))
    out["gamma"] = png(1, 1, 2, 8, [bytes([128, 128, 128])],
                       png_chunk(b"gAMA", struct.pack(">I", 100000)))
    return out


def oiio_seeds():
    """JPEG, WebP, EXR and 16-bit PNG made by oiiotool (openimageio-tools), when it is there."""
    tool = shutil.which("oiiotool")
    if not tool:
        return {}
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        jobs = {
            "jpeg": ["--pattern", "fill:top=1,0,0:bottom=0,0,1", "8x8", "3", "-o", "x.jpg"],
            "grey-jpeg": ["--pattern", "constant:color=0.5", "4x4", "1", "-o", "x.jpg"],
            "webp": ["--pattern", "checker:width=2:height=2", "4x4", "4", "-o", "x.webp"],
            "exr-half": ["--pattern", "fill:left=0,0,0,1:right=2,1,0.5,1", "4x2", "4", "-d", "half",
                         "-o", "x.exr"],
            "exr-float": ["--pattern", "constant:color=0.25,0.5,1", "2x2", "3", "-d", "float", "-o",
                          "x.exr"],
            "png16": ["--pattern", "fill:top=0,0,0:bottom=1,1,1", "2x4", "3", "-d", "uint16", "-o",
                      "x.png"],
        }
        for name, args in jobs.items():
            path = os.path.join(tmp, args[-1])
            if os.path.exists(path):
                os.remove(path)
            if subprocess.run([tool] + args, cwd=tmp, capture_output=True).returncode == 0:
                with open(path, "rb") as f:
                    out[name] = f.read()
    return out


OBJ_SEEDS = {
    "triangle": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    "quad-uv-normals": ("# a quad with texture coordinates and normals\n"
                        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
                        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
                        "f 1/1/1 2/2/1 3/3/1 4/4/1\n"),
    "cube-negative": ("o cube\nmtllib cube.mtl\nusemtl red\ng side\ns 1\n"
                      "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\n"
                      "v -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
                      "f -8 -5 -6 -7\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n"),
    "pentagon-crlf": "v 0 1 0\r\nv 0.95 0.31 0\r\nv 0.59 -0.81 0\r\nv -0.59 -0.81 0\r\n"
                     "v -0.95 0.31 0\r\nvn 0 0 0\r\nf 1//1 2//1 3//1 4//1 5//1\r\n",
    "degenerate-and-lines": ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0.5 0.5\n"
                             "f 1/1 1/1 2/1\nf 1/1 2/1 3/1\nf 1 2\nl 1 2\np 3\nf 2 3 4\n"),
    "colours-and-weights": "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nvt 0 0 0\nvt 1 0\n"
                           "vt 0 1\nf 1/1 2/2 3/3\n",
}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--source", required=True)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    if os.path.isdir(args.out):
        shutil.rmtree(args.out)
    corpus = Corpus(args.out)

    with open(os.path.join(args.source, "docs", "protocol.md"), encoding="utf-8") as f:
        blocks = doc_blocks(f.read())
    documents, ops = [], []
    for tag, text in blocks:
        value = json.loads(text)
        if tag == "document":
            documents.append(text)
        elif tag == "op":
            ops.append(text)
        else:  # a recipe: its document and its ops
            documents.append(json.dumps(value["document"]))
            ops.extend(json.dumps(o) for o in value["ops"])
    examples = sorted(os.listdir(os.path.join(args.source, "examples")))
    for name in examples:
        if not name.endswith(".json"):
            continue
        with open(os.path.join(args.source, "examples", name), encoding="utf-8") as f:
            recipe = json.load(f)
        documents.append(json.dumps(recipe["document"]))
        ops.extend(json.dumps(o) for o in recipe["ops"] if len(json.dumps(o)) < 8000)

    for text in documents:
        corpus.add("fuzz_document", text, "doc")
        corpus.json_words("fuzz_document", json.loads(text))
    for text in ops:
        corpus.add("fuzz_op", text, "op")
        corpus.json_words("fuzz_op", json.loads(text))

    # Client messages: every op inside an op message, and each other type by hand.
    messages = [{"type": "op", "seq": i + 1, "op": json.loads(o)} for i, o in enumerate(ops)]
    messages += [
        {"type": "hello", "protocol": 1, "doc": "fig7-trefoil", "token": "x" * 32, "name": "ann"},
        {"type": "undo", "seq": 3}, {"type": "redo", "seq": 4},
        {"type": "view", "views": ["model", "plane"], "width": 640, "height": 480,
         "camera": {"yaw": 20, "pitch": 10, "distance": 3, "fovY": 40}, "light": [0, 1, 1],
         "localLight": [0, 0.5, 1], "planeExtent": 1.5, "planeSize": 256, "quality": "lossy",
         "format": "jpeg"},
        {"type": "view", "views": []},
        {"type": "follow", "client": 2}, {"type": "follow"},
        {"type": "presence", "cursor": {"area": "plane", "x": 0.1, "y": -0.2}, "config": 1,
         "tool": "brush"},
        {"type": "presence"},
        {"type": "pick", "seq": 5, "x": 10, "y": 20},
        {"type": "ping", "t": 1234.5},
        {"type": "weights", "seq": 6, "light": [0.3, 0.2, 0.9]},
    ]
    for m in messages:
        text = json.dumps(m)
        if len(text) < 8000:
            corpus.add("fuzz_client_message", text, m["type"])
        corpus.json_words("fuzz_client_message", m)
    corpus.words["fuzz_client_message"] |= corpus.words["fuzz_op"]
    for target in ("fuzz_document", "fuzz_op", "fuzz_client_message"):
        corpus.words[target] |= {"{", "}", "[", "]", ",", ":", "true", "false", "null", "-0",
                                 "1e308", '"\\u0000"', '"\\ud800"'}

    images = dict(png_seeds())
    images.update(oiio_seeds())
    for name, data in images.items():
        corpus.add("fuzz_image", data, name)
    corpus.words["fuzz_image"] = set(("IHDR", "IDAT", "IEND", "PLTE", "tRNS",
                                                         "gAMA", "sRGB", "iCCP", "cHRM", "VP8 ",
                                                         "VP8L", "VP8X", "ALPH", "RIFF", "WEBP"))
    for name, text in OBJ_SEEDS.items():
        corpus.add("fuzz_obj", text, name)
    corpus.words["fuzz_obj"] = {"v ", "vn ", "vt ", "f ", "/", "//", "-1", "# ", "mtllib ",
                                "usemtl ", "o ", "g ", "s ", "l ", "p ", "\r\n", "1e38", "nan"}

    # REST: structured seeds (byte 0: route in openapi.json sorted by path then method, as
    # fuzz_rest.cpp sorts restRoutes(); byte 1: token/document/content type; then the path tail,
    # a newline and the body) and raw ones (byte 0xff, then the request as it is).
    with open(os.path.join(args.source, "server", "openapi.json"), encoding="utf-8") as f:
        paths = json.load(f)["paths"]
    routes = sorted((p, m) for p, methods in paths.items() for m in methods)
    index = {route: i for i, route in enumerate(routes)}
    static = len(routes)
    EDIT, OWNER, VIEW, NONE, QUERY = 0x02, 0x01, 0x03, 0x00, 0x04
    OCTET = 0x20
    first_doc = documents[0]
    stroke = [[0.3, 0], [0.2, 0.2], [0, 0.3], [-0.2, 0.2], [-0.3, 0], [-0.2, -0.2], [0, -0.3],
              [0.2, -0.2]]
    requests = [
        (("/api/config", "get"), NONE, "", ""),
        (("/api/openapi.json", "get"), NONE, "", ""),
        (("/api/examples", "get"), NONE, "", ""),
        (("/api/docs", "get"), OWNER, "", ""),
        (("/api/docs", "post"), NONE, "", '{"name": "new", "example": "fig9-smiley"}'),
        (("/api/docs", "post"), NONE, "", '{"document": %s}' % first_doc),
        (("/api/docs", "post"), NONE, "", "{}"),
        (("/api/docs/{id}", "get"), EDIT, "", ""),
        (("/api/docs/{id}", "get"), VIEW, "", ""),
        (("/api/docs/{id}", "get"), QUERY, "", ""),
        (("/api/docs/{id}", "put"), EDIT, "", '{"document": %s, "author": "fuzz"}' % first_doc),
        (("/api/docs/{id}", "delete"), EDIT, "", ""),
        (("/api/docs/{id}/rename", "post"), EDIT, "", '{"name": "renamed"}'),
        (("/api/docs/{id}/duplicate", "post"), VIEW, "", '{"name": "copy"}'),
        (("/api/docs/{id}/duplicate", "post"), VIEW, "", ""),
        (("/api/docs/{id}/ops", "get"), VIEW, "?since=0&limit=10", ""),
        (("/api/docs/{id}/versions/{version}", "get"), VIEW, "0", ""),
        (("/api/docs/{id}/render", "get"), VIEW, "?size=32x32&light=0,1,1&format=png", ""),
        (("/api/docs/{id}/render", "get"), VIEW,
         "?size=24x16&view=plane&light=0,1,1&camera=20,10,3,40&format=exr", ""),
        (("/api/docs/{id}/render", "get"), VIEW, "?size=16x16&format=webp", ""),
        (("/api/docs/{id}/pick", "post"), VIEW, "",
         '{"x": 8, "y": 8, "width": 32, "height": 32, "light": [0, 1, 1]}'),
        (("/api/docs/{id}/layers/{config}/{layer}", "post"), EDIT | OCTET, "0/color",
         images["rgba8"]),
        (("/api/docs/{id}/layers/{config}/{layer}", "post"), EDIT | OCTET, "1/intensity",
         images["grey16"]),
        (("/api/docs/{id}/mesh", "post"), EDIT | OCTET, "", OBJ_SEEDS["quad-uv-normals"]),
        (("/api/docs/{id}/export", "get"), VIEW, "", ""),
        (("/api/docs/{id}/shader", "get"), VIEW, "", ""),
        (("/api/fit", "post"), NONE, "", json.dumps({"points": stroke, "controls": 8})),
        (None, NONE, "index.html", ""),
        (None, NONE, "js/app.js", ""),
    ]
    for text in ops[:30]:
        requests.append((("/api/docs/{id}/ops", "post"), EDIT, "", '{"op": %s}' % text))
    requests.append((("/api/docs/{id}/ops", "post"), EDIT, "",
                     '{"ops": [%s], "author": "fuzz"}' % ", ".join(ops[:3])))
    for route, flags, tail, body in requests:
        byte0 = static if route is None else index[route]
        assert byte0 < 0xF0
        body = body if isinstance(body, bytes) else body.encode()
        data = bytes([byte0, flags]) + tail.encode() + b"\n" + body
        corpus.add("fuzz_rest", data, "route%02d" % byte0)
    raw = [
        "GET /api/docs/fuzz HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer {edit}\r\n\r\n",
        "GET /api/docs HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer {owner}\r\n\r\n"
        "GET /api/config HTTP/1.1\r\nHost: [::1]:8080\r\n\r\n",
        "POST /api/docs/fuzz/ops?token={edit} HTTP/1.1\r\nContent-Type: application/json\r\n"
        "Content-Length: 52\r\n\r\n"
        '{"op": {"kind": "set-diffuse", "color": [1, 0, 0]}}',
        "POST /api/fit HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n5\r\n{\"a\":\r\n0\r\n\r\n",
        "POST /api/docs HTTP/1.1\r\nContent-Length: 2\r\nContent-Length: 2\r\n\r\n{}",
        "POST /api/docs HTTP/1.1\r\nContent-Length: 99999999999\r\n\r\n{}",
        "HEAD /api/docs/fuzz/export HTTP/1.1\r\nAuthorization: Bearer {view}\r\n\r\n",
        "OPTIONS /api/docs HTTP/1.1\r\n\r\n",
        "GET /../../../etc/passwd HTTP/1.1\r\n\r\n",
        "GET /api/docs/fuzz/render?size=16x16&light=1,1,1&token={view} HTTP/1.0\r\n\r\n",
        "POST /api/docs/fuzz/layers/0/color HTTP/1.1\r\nAuthorization: Bearer {edit}\r\n"
        "Content-Type: multipart/form-data; boundary=b\r\nContent-Length: 61\r\n\r\n"
        "--b\r\nContent-Disposition: form-data; name=\"f\"\r\n\r\nxyz\r\n--b--\r\n",
        "PUT /api/docs/fuzz HTTP/1.1\r\nAuthorization: Bearer {edit}\r\nRange: bytes=0-1,5-\r\n"
        "Content-Length: 2\r\n\r\n{}",
    ]
    for i, text in enumerate(raw):
        corpus.add("fuzz_rest", b"\xff" + text.encode(), "raw%02d" % i)
    corpus.words["fuzz_rest"] = set((
                             "GET ", "POST ", "PUT ", "DELETE ", "HEAD ", " HTTP/1.1\r\n",
                             "\r\n", "Content-Length: ", "Content-Type: ",
                             "Transfer-Encoding: ", "Authorization: Bearer ", "{owner}", "{edit}",
                             "{view}", "?token=", "/api/docs/fuzz", "/api/docs/fig7-trefoil",
                             "application/json", "multipart/form-data; boundary=", "Range: bytes=",
                             "Connection: keep-alive", "Expect: 100-continue"))
    corpus.words["fuzz_rest"] |= corpus.words["fuzz_op"]

    corpus.write_dicts()
    with open(os.path.join(args.out, ".stamp"), "w") as f:
        json.dump(corpus.counts, f, sort_keys=True)
    print("make_seeds: " + ", ".join("%s %d" % kv for kv in sorted(corpus.counts.items())))


if __name__ == "__main__":
    main()
