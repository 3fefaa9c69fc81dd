#!/usr/bin/env python3
"""Writes the text and frame seeds of tests/fuzz/corpus/ (the store seed: make_store_seed.sh).

Frames follow ../shared/protocols/star-sensor-link.md (little endian, CRC-16/CCITT-FALSE over
type, length and payload). The sensor and instrument seeds start with the two bytes the targets
read first: write size - 1 and the time between writes in ms.
"""
import binascii
import pathlib
import shutil
import struct

here = pathlib.Path(__file__).resolve().parent
corpus = here / "corpus"
repo = here.parent.parent


def frame(kind, payload):
    body = struct.pack("<BH", kind, len(payload)) + payload
    return b"\xeb\x90" + body + struct.pack("<H", binascii.crc_hqx(body, 0xFFFF))


def star(x, y, grey, peak, pixels, flags):
    return struct.pack("<iiIHBB", round(x * 65536), round(y * 65536), grey, peak, pixels, flags)


def star_list(counter, mid_us, stars):
    return frame(1, struct.pack("<IQIHB", counter, mid_us, 140000, 0, len(stars)) + b"".join(stars))


def window(counter, w, h):
    grey = b"".join(struct.pack("<H", 10 + i) for i in range(w * h))
    return frame(2, struct.pack("<IBHHBB", counter, 0, 509, 509, w, h) + grey)


health = frame(3, struct.pack("<QhHI", 1_000_000, 2150, 0, 0))
one_star = star_list(7, 1_070_000, [star(511.5, 511.5, 900, 120, 9, 0)])
three_stars = star_list(8, 1_210_000, [star(100.25, 200.5, 500, 80, 7, 0),
                                       star(511.0, 512.0, 4000, 255, 12, 1),
                                       star(900.75, 10.125, 300, 40, 5, 4)])


def write(target, name, data):
    (corpus / target / name).write_bytes(data)


write("sensor_decoder", "one-star", b"\xff\x00" + one_star)
write("sensor_decoder", "list-window-health-split", b"\x06\x01" + three_stars + window(8, 5, 5) + health)
write("sensor_decoder", "garbage-then-frame", b"\x10\x00" + b"\xeb\x90\x01\xff\xff\x00\xeb" + one_star)
write("sensor_decoder", "empty-list", b"\xff\x00" + star_list(1, 0, []))

for i, reply in enumerate([b"OK\r\n", b"12.345678\r\n", b"-0.000010\r\n", b"10.0000\r\n", b"0.000050\r\n",
                           b"200\r\n", b"-180.0000,180.0000\r\n", b"5\r\n",
                           b"StarBench,TT-2AX-SIM,SIM0001,1.0.0\r\n", b"0,\"No error\"\r\n",
                           b"-222,\"Data out of range\"\r\n", b"ERR 201,\"Axis in fault\"\r\n"]):
    write("turntable_reply", f"reply-{i:02d}", reply)
for i, reply in enumerate([b"OK\r\n", b"4.00\r\n", b"-1.00\r\n", b"560,820\r\n", b"ON\r\n", b"OFF\r\n", b"3\r\n",
                           b"StarBench,SS-1-SIM,SIM0002,1.0.0\r\n", b"0,\"No error\"\r\n",
                           b"ERR 301,\"Lamp failure\"\r\n"]):
    write("star_simulator_reply", f"reply-{i:02d}", reply)

turntable_session = [b"*IDN?", b"AX1:ENAB ON", b"AX2:ENAB ON", b"AX1:RATE 20.0000", b"AX1:ACC 100.0000",
                     b"AX1:WIN 0.000050", b"AX1:DWEL 50", b"AX1:POS 1.00000", b"AX2:POS -0.50000", b"AX1:STAT?",
                     b"AX1:POS?", b"AX2:TARG?", b"AX1:LIM?", b"AX1:STOP", b"STOP", b"AX1:CLR", b"SYST:ERR?",
                     b"*RST", b"AX3:POS 1", b"AX1:POS 999"]
write("turntable_sim", "session-one-write", b"\xff\x00" + b"\n".join(turntable_session) + b"\n")
write("turntable_sim", "session-slow-split", b"\x07\x32" + b"\n".join(turntable_session[:12]) + b"\n")
star_session = [b"*IDN?", b"LAMP ON", b"MAG 4.00", b"BAND 560,820", b"STAT?", b"MAG?", b"BAND?", b"LAMP?",
                b"MAG 9.5", b"BAND 900,500", b"LAMP MAYBE", b"SYST:ERR?", b"LAMP OFF", b"*RST"]
write("star_simulator_sim", "session-one-write", b"\xff\x00" + b"\n".join(star_session) + b"\n")
write("star_simulator_sim", "session-slow-split", b"\x04\x64" + b"\n".join(star_session[:8]) + b"\n")

for toml in sorted((repo / "configs" / "benches").glob("*.toml")):
    shutil.copy(toml, corpus / "bench_config" / toml.name)
for toml in sorted((repo / "configs" / "campaigns").glob("*.toml")):
    shutil.copy(toml, corpus / "campaign_config" / toml.name)
