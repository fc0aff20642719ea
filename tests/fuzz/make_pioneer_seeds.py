#!/usr/bin/env python3
# Writes the pioneer fuzzer's seeds (tests/fuzz/corpus/pioneer/*.bin) from packets built
# here by pioneer-protocol.md §2-§6. Input layout (fuzz_pioneer.cpp): one mode byte, then
# chunks [length byte][bytes], one chunk per serial read. Run by hand; the output is committed.
import os
import struct
import sys


def checksum(body):
    s = 0
    i = 0
    while i + 1 < len(body):
        s = (s + (body[i] << 8 | body[i + 1])) & 0xFFFF
        i += 2
    if i < len(body):
        s ^= body[i]
    return s


def packet(ptype, data=b""):
    body = bytes([ptype]) + bytes(data)
    return b"\xFA\xFB" + bytes([len(body) + 2]) + body + struct.pack(">H", checksum(body))


def sip(x=0, y=0, heading=0, left=0, right=0, moving=False, flags=1, sonar=(), tail=b"\0" * 5):
    d = struct.pack("<HHhhhBBBhHB", x & 0x7FFF, y & 0x7FFF, heading, left, right, 128, 0, 0, 0, flags, 0)
    d += bytes([len(sonar)])
    for disc, rng in sonar:
        d += struct.pack("<BH", disc, rng)
    return packet(0x33 if moving else 0x32, d + tail)


def identity(name, cls, sub):
    return packet(2, b"".join(s.encode() + b"\0" for s in (name, cls, sub)))


def chunks(*parts):
    out = b""
    for p in parts:
        for i in range(0, len(p), 255):
            piece = p[i:i + 255]
            out += bytes([len(piece)]) + piece
    return out


def drive(n, v=200, start_x=0):
    return [sip(x=start_x + i * 15, left=v, right=v, moving=True) for i in range(n)]


handshake = [packet(0), packet(1), identity("Bot", "Pioneer", "p2at8+"), sip()]
seeds = {
    # The whole session from the robot's side, one packet per read.
    "session_p2at8plus.bin": bytes([0x00]) + chunks(*handshake, *drive(6)),
    # After a correct handshake: driving across the 15-bit X rollover, sonar readings.
    "rollover_sonar.bin": bytes([0x01]) + chunks(*drive(5, 300, 0x7FF0),
                                                sip(sonar=((0, 500), (3, 1200), (7, 65535)))),
    # Faults: leading garbage, a bad checksum, a packet split across reads, a short SIP.
    "faults.bin": bytes([0x03]) + chunks(b"\x00\x13\xFA\x07", sip()[:-1] + b"\x00", sip()[:7], sip()[7:],
                                       packet(0x32, b"\x01\x02"), sip(moving=True)),
    # Other packet types: CONFIGpac, ENCODERpac, a microcontroller reset.
    "other_packets.bin": bytes([0x05]) + chunks(packet(0x20, bytes(range(40))), packet(0x90, b"\x10\x00\x20\x00"),
                                              sip(), packet(0xFE)),
    # An unknown subclass, accepted with given factors (mode bit 3).
    "unknown_subclass.bin": bytes([0x0E]) + chunks(packet(0), packet(1), identity("X", "Pioneer", "p9xx"),
                                                 sip(), *drive(3, -150)),
    # Host commands as the simulator receives them (also parsed as robot packets).
    "host_commands.bin": bytes([0x80]) + chunks(packet(0), packet(1), packet(2), packet(1), packet(4, b"\x3B\x01\x00"),
                                              packet(11, b"\x3B\xC8\x00"), packet(21, b"\x1B\x0A\x00"),
                                              packet(32, b"\x3B\x05\x05"), packet(0), packet(29), packet(55),
                                              packet(15, b"\x2B\x02hi"), packet(2)),
}

out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "corpus", "pioneer")
for name, data in seeds.items():
    with open(os.path.join(out_dir, name), "wb") as f:
        f.write(data)
