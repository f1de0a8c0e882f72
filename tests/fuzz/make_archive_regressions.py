#!/usr/bin/env python3
"""Writes tests/fuzz/archive_regressions/*.wsa: hand-made archives of issue 29, each refused by
today's reader (tests: service_archive_test ArchiveInput.*, the archive fuzzer's seeds).

An independent writer of the format of orchestrator/README.md ("Archives"), with Python's lzma
and hashlib: good.wsa, one study, one point, one run and their link (first taken from the
archive section_a_L-engine2.wsa, in the git history at f33cfa7), imports; each other file changes
one thing of it.

    python3 tests/fuzz/make_archive_regressions.py SOURCE_DIR
"""
import copy
import hashlib
import json
import lzma
import os
import struct
import sys

src = sys.argv[1] if len(sys.argv) > 1 else "."
out = os.path.join(src, "tests/fuzz/archive_regressions")
MAGIC = b"\x89WSWPARC\r\n\x1a\n"
PRODUCER = b"wetsweep 0.1.0 (engine 0.1.0, store schema 4)"


def unpack(b):
    n = struct.unpack("<H", b[16:18])[0]
    size, xz = struct.unpack("<QQ", b[18 + n:34 + n])
    return json.loads(lzma.decompress(b[34 + n:34 + n + xz]))


def pack(payload, claimed=None, fmt=1):
    text = payload if isinstance(payload, bytes) else json.dumps(payload, sort_keys=True, separators=(",", ":")).encode()
    xz = lzma.compress(text, format=lzma.FORMAT_XZ, check=lzma.CHECK_CRC64, preset=6)
    head = MAGIC + struct.pack("<IH", fmt, len(PRODUCER)) + PRODUCER
    head += struct.pack("<QQ", len(text) if claimed is None else claimed, len(xz))
    body = head + xz
    return body + hashlib.sha256(body).digest()


good = unpack(open(os.path.join(out, "good.wsa"), "rb").read())

DEEP = "[" * 1000000 + "]" * 1000000  # a million levels: once a stack overflow wherever it was read


def variant(name, change):
    p = copy.deepcopy(good)
    change(p)
    return name, pack(p)


def spec_with_negative_L(p):
    spec = json.loads(p["studies"][0]["spec_json"])
    spec["grid"]["L"] = -5
    p["studies"][0]["spec_json"] = json.dumps(spec)


def point_with_huge_L(p):
    point = json.loads(p["points"][0]["point_json"])
    point["scene"]["L"] = 4.5584e96
    p["points"][0]["point_json"] = json.dumps(point)


files = [
    variant("deep-spec.wsa", lambda p: p["studies"][0].update(spec_json=DEEP)),
    variant("deep-point.wsa", lambda p: p["points"][0].update(point_json=DEEP)),
    variant("deep-series.wsa", lambda p: p["runs"][0].update(series_json=DEEP)),
    variant("version-number.wsa", lambda p: p.update(wetsweep_version=7)),
    variant("study-id-max.wsa", lambda p: (p["studies"][0].update(id=2**63 - 1), p["points"][0].update(study_id=2**63 - 1))),
    variant("study-id-zero.wsa", lambda p: (p["studies"][0].update(id=0), p["points"][0].update(study_id=0))),
    variant("study-id-negative.wsa", lambda p: (p["studies"][0].update(id=-3), p["points"][0].update(study_id=-3))),
    variant("run-id-max.wsa", lambda p: (p["runs"][0].update(id=2**63 - 1), p["links"][0].update(run_id=2**63 - 1))),
    variant("spec-L-negative.wsa", spec_with_negative_L),
    variant("point-round-text.wsa", lambda p: p["points"][0].update(round="two")),
    # a side no cell list holds: once undefined behaviour (a cell count past int) while checked
    variant("point-L-huge.wsa", point_with_huge_L),
    # 175 bytes announcing 512 MiB: once 537 MB of memory and 1.6 s of the write lock
    ("claims-512MiB.wsa", pack(b"{}", claimed=512 << 20)),
]
os.makedirs(out, exist_ok=True)
for name, b in files:
    with open(os.path.join(out, name), "wb") as f:
        f.write(b)
    print(f"{name}: {len(b)} bytes")
