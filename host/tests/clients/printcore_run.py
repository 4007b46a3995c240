"""Prints a G-code file through Printrun's printcore (installed by the test) on the Marlin
door's pseudo-terminal, then waits for the moves (M400) and asks M114.

Usage: python3 printcore_run.py PORT GCODE_FILE [CORRUPT_LINE_NUMBER]
With a line number, the first time printcore writes that numbered line one digit of it is
changed (its checksum left as it was): the door must ask for it again and printcore resend it.
Prints one JSON object: what printcore received (M114's answer, Resend requests, errors).
"""
import json
import sys
import time

from printrun import gcoder
from printrun.printcore import printcore

port, path = sys.argv[1], sys.argv[2]
corrupt = int(sys.argv[3]) if len(sys.argv) > 3 else None

received = []
p = printcore()
p.recvcb = received.append
p.connect(port, 115200)
deadline = time.time() + 30
while not p.online:
    if time.time() > deadline:
        print(json.dumps({"error": "printcore never saw the printer online", "received": received}))
        sys.exit(1)
    time.sleep(0.05)

corrupted = []
write = p.printer.write


def corrupting_write(data):
    text = data.decode("ascii")
    if corrupt is not None and not corrupted and text.startswith(f"N{corrupt} "):
        body, _, sum_ = text.partition("*")
        # Change the last digit of the line (a coordinate), keep the checksum.
        i = max(k for k, c in enumerate(body) if c.isdigit())
        bad = body[:i] + str((int(body[i]) + 1) % 10) + body[i + 1:]
        corrupted.append(bad + "*" + sum_.strip())
        data = (bad + "*" + sum_).encode("ascii")
    return write(data)


p.printer.write = corrupting_write

lines = [l.rstrip("\n") for l in open(path)]
p.startprint(gcoder.LightGCode(lines))
deadline = time.time() + 240
while p.printing:
    if time.time() > deadline:
        print(json.dumps({"error": "the print did not end", "received": received[-40:]}))
        sys.exit(1)
    time.sleep(0.05)


def ask(cmd, want):
    """Sends cmd and waits for the line starting with want, then for its ok."""
    start = len(received)
    p.send_now(cmd)
    deadline = time.time() + 60
    while time.time() < deadline:
        got = [l for l in received[start:] if l.startswith(want)]
        oks = [l for l in received[start:] if l.startswith("ok")]
        if (got or not want) and oks:
            return got[0] if got else oks[0]
        time.sleep(0.02)
    return None


ask("M400", "ok")
m114 = ask("M114", "X:")
p.disconnect()
print(json.dumps({
    "m114": m114,
    "resends": [l for l in received if l.lower().startswith("resend")],
    "errors": [l for l in received if l.startswith("Error")],
    "corrupted": corrupted,
    "sent": len(p.sent),
}))
