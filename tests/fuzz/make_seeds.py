#!/usr/bin/env python3
"""Writes the hand-made seed corpora of tests/fuzz/corpus (small valid inputs of each format).

The E57 seeds come from engine::writeE57 instead (see docs/FUZZING.md); run from the repo root:
python3 tests/fuzz/make_seeds.py
"""
import os
import struct

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")
POINTS = [(0.0, 0.0, 0.0), (1000.5, 0.0, 2.0), (0.0, 800.25, 1.0), (1000.0, 800.0, -3.5)]


def put(target, name, data):
    os.makedirs(os.path.join(ROOT, target), exist_ok=True)
    with open(os.path.join(ROOT, target, name), "wb") as f:
        f.write(data.encode() if isinstance(data, str) else data)


def ply_header(fmt, props, extra=""):
    lines = ["ply", "format %s 1.0" % fmt, "comment seed", "element vertex %d" % len(POINTS)]
    lines += ["property %s %s" % (t, n) for t, n in props]
    return "\n".join(lines) + "\n" + extra + "end_header\n"


def ply():
    put("ply", "ascii.ply", ply_header("ascii", [("float", "x"), ("float", "y"), ("float", "z")])
        + "".join("%g %g %g\n" % p for p in POINTS))
    put("ply", "ascii_crlf_extra.ply",
        (ply_header("ascii", [("double", "x"), ("double", "y"), ("double", "z"),
                              ("uchar", "red"), ("float", "intensity")],
                    "element face 1\nproperty list uchar int vertex_indices\n")
         + "".join("%g %g %g 7 0.5\n" % p for p in POINTS) + "3 0 1 2\n").replace("\n", "\r\n"))
    props = [("float", "x"), ("float", "y"), ("float", "z")]
    put("ply", "binary_le_float.ply", ply_header("binary_little_endian", props).encode()
        + b"".join(struct.pack("<3f", *p) for p in POINTS))
    put("ply", "binary_be_float.ply", ply_header("binary_big_endian", props).encode()
        + b"".join(struct.pack(">3f", *p) for p in POINTS))
    dprops = [("double", "x"), ("double", "y"), ("double", "z"), ("ushort", "intensity")]
    put("ply", "binary_le_double.ply", ply_header("binary_little_endian", dprops).encode()
        + b"".join(struct.pack("<3dH", *p, 9) for p in POINTS))
    put("ply", "binary_nan.ply", ply_header("binary_little_endian", props).encode()
        + b"".join(struct.pack("<3f", *p) for p in POINTS[:3]) + struct.pack("<3f", float("nan"), 0, 0))


def pcd_header(fields, sizes, types, data, counts=None):
    n = len(POINTS)
    return ("# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS %s\nSIZE %s\nTYPE %s\n"
            "COUNT %s\nWIDTH %d\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA %s\n"
            % (" ".join(fields), " ".join(map(str, sizes)), " ".join(types),
               " ".join(map(str, counts or [1] * len(fields))), n, n, data))


def lzf_literal(raw):
    """LZF stream of literal runs only (control byte 0..31 = that many plus one bytes)."""
    out = b""
    for i in range(0, len(raw), 32):
        chunk = raw[i:i + 32]
        out += bytes([len(chunk) - 1]) + chunk
    return out


def pcd():
    xyz = (["x", "y", "z"], [4, 4, 4], ["F", "F", "F"])
    put("pcd", "ascii.pcd", pcd_header(*xyz, "ascii") + "".join("%g %g %g\n" % p for p in POINTS))
    put("pcd", "ascii_rgb.pcd", pcd_header(["x", "y", "z", "rgb"], [4, 4, 4, 4], ["F", "F", "F", "U"],
                                           "ascii") + "".join("%g %g %g 255\n" % p for p in POINTS))
    put("pcd", "binary.pcd", pcd_header(*xyz, "binary").encode()
        + b"".join(struct.pack("<3f", *p) for p in POINTS))
    put("pcd", "binary_double.pcd", pcd_header(["x", "y", "z"], [8, 8, 8], ["F", "F", "F"],
                                               "binary").encode()
        + b"".join(struct.pack("<3d", *p) for p in POINTS))
    # binary_compressed stores the fields column by column.
    raw = b"".join(b"".join(struct.pack("<f", p[k]) for p in POINTS) for k in range(3))
    body = lzf_literal(raw)
    put("pcd", "binary_compressed.pcd", pcd_header(*xyz, "binary_compressed").encode()
        + struct.pack("<II", len(body), len(raw)) + body)


def text():
    put("text", "plain.xyz", "".join("%g %g %g\n" % p for p in POINTS))
    put("text", "extra_columns.xyz", "# comment\n" + "".join("%g\t%g\t%g\t12 200 100 50\n" % p for p in POINTS))
    put("text", "count.pts", "%d\n" % len(POINTS) + "".join("%g %g %g 5\n" % p for p in POINTS))
    put("text", "header.csv", "x,y,z\r\n" + "".join("%g,%g,%g\r\n" % p for p in POINTS))
    put("text", "bom_semicolon.txt", b"\xef\xbb\xbf" + "".join("%e;%e;%e\n" % p for p in POINTS).encode())


def ptx():
    def station(cols, rows, pts, t=(0, 0, 0)):
        s = "%d\n%d\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n" % (cols, rows)
        s += "1 0 0 0\n0 1 0 0\n0 0 1 0\n%g %g %g 1\n" % t
        return s + "".join("%g %g %g 0.5\n" % p for p in pts)
    pts = [(x / 1000, y / 1000, z / 1000) for x, y, z in POINTS]
    put("ptx", "one_station.ptx", station(2, 2, pts))
    put("ptx", "two_stations.ptx", station(2, 2, pts) + station(1, 2, [pts[0], (0, 0, 0)], (5, 1, 0)))
    put("ptx", "rgb.ptx", station(4, 1, pts).replace(" 0.5\n", " 0.5 10 20 30\n"))


def las_file(minor, point_format, record_bytes, pts, scale=0.001, offset=(1000.0, 2000.0, 10.0)):
    header_bytes = 375 if minor >= 4 else 227
    h = bytearray(header_bytes)
    h[0:4] = b"LASF"
    h[24] = 1
    h[25] = minor
    struct.pack_into("<H", h, 94, header_bytes)
    struct.pack_into("<I", h, 96, header_bytes)
    h[104] = point_format
    struct.pack_into("<H", h, 105, record_bytes)
    struct.pack_into("<I", h, 107, 0 if minor >= 4 else len(pts))
    struct.pack_into("<3d", h, 131, scale, scale, scale)
    struct.pack_into("<3d", h, 155, *offset)
    xs = [p[0] for p in pts]
    ys = [p[1] for p in pts]
    zs = [p[2] for p in pts]
    struct.pack_into("<6d", h, 179, max(xs), min(xs), max(ys), min(ys), max(zs), min(zs))
    if minor >= 4:
        struct.pack_into("<Q", h, 247, len(pts))
    body = b""
    for x, y, z in pts:
        raw = [round((v - o) / scale) for v, o in zip((x, y, z), offset)]
        body += struct.pack("<3i", *raw) + bytes(record_bytes - 12)
    return bytes(h) + body


def las():
    pts = [(1000 + x / 1000, 2000 + y / 1000, 10 + z / 1000) for x, y, z in POINTS]
    put("las", "v12_format0.las", las_file(2, 0, 20, pts))
    put("las", "v12_format3.las", las_file(2, 3, 34, pts))
    put("las", "v14_format6.las", las_file(4, 6, 30, pts))


def bodies():
    put("check_body", "minimal.json", '{"upper_scan": 1, "lower_scan": 2}')
    put("check_body", "tolerance.json", '{"upper_scan": 13, "lower_scan": 14, "tolerance_mm": 7.5}')
    # An unknown key is refused (issue 15), so the valid seed exercises escapes and order instead.
    put("check_body", "escaped.json", '{"tolerance_mm":1e1,"lower_scan":2,"upper\\u005fscan":1}')
    put("station_transform", "identity.json", "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]")
    put("station_transform", "rotated_flat.json", "[0,-1,0,1500.5, 1,0,0,-20, 0,0,1,3.25, 0,0,0,1]")


if __name__ == "__main__":
    ply()
    pcd()
    text()
    ptx()
    las()
    bodies()
