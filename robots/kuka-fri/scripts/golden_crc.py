#!/usr/bin/env python3
"""CRC-32 (zlib) trailers of the SDK 2.7 golden datagrams in tests/golden.rs.

The message bodies are written by hand from the field numbers (see the
comments in tests/golden.rs); this script only frames them as SDK 2.7 does:
u32 LE length, body, u32 LE zlib CRC-32 of the body. Run:
    python3 robots/kuka-fri/scripts/golden_crc.py
"""
import zlib

Q = "0a12" + "09000000000000f03f" + "09000000000000e0bf"       # JointValues [1.0, -0.5]
TAU = "1209" + "090000000000000040"                            # field 2, JointValues [2.0]
bodies = {
    "monitoring_27": (
        "0a09" + "08c2a29101" + "1005" + "1803"                # header 0x245142, 5, 3
        + "120c" + "0807" + "1000" + "2802" + "2802" + "3002" + "3802"   # robot info
        + "1a31" + Q + TAU
        + "3209" + "09000000000000e03f"                        # externalForce [0.5]
        + "7a05" + "080a" + "10f403"                           # timestamp 10 s 500 ns
        + "2208" + "0804" + "1003" + "1801" + "2001"           # connection info
        + "2a18" + Q + "5003" + "5801"                         # ipo data
    ),
    "command_27": (
        "0a08" + "0881800d" + "1007" + "1805"                  # header 0x34001, 7, 5
        + "121f" + Q + "1209" + "09000000000000e03f"           # jointPosition, wrench [0.5]
    ),
}
for name, hexs in bodies.items():
    b = bytes.fromhex(hexs)
    crc = zlib.crc32(b) & 0xFFFFFFFF
    print(name, "len", len(b), "length prefix", len(b).to_bytes(4, "little").hex(),
          "crc", crc.to_bytes(4, "little").hex())
