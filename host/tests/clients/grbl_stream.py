"""A character-counting GRBL sender (the scheme Grbl's documentation describes): keeps as many
lines in flight as fit Grbl's 128-byte receive buffer, counting the bytes of every line not yet
answered by `ok` or `error:N`, and asks `?` every 50 ms meanwhile, timing each answer.

Usage: python3 grbl_stream.py PORT GCODE_FILE
Prints one JSON object: lines sent, oks, errors, seconds, the most bytes ever in flight, the
status answers' latencies (ms) and the last status line.
"""
import json
import select
import sys
import time

import serial

RX = 128
port, path = sys.argv[1], sys.argv[2]
lines = [l.strip() for l in open(path) if l.strip()]
s = serial.Serial(port, 115200, timeout=0)

# A soft reset first, as senders do on connecting: the welcome says the door is ready.
buf = b""
s.write(b"\x18")
deadline = time.time() + 10
while b"Grbl 1.1" not in buf:
    buf += s.read(4096)
    if time.time() > deadline:
        print(json.dumps({"error": "no welcome after a soft reset", "got": buf.decode("latin1")}))
        sys.exit(1)
    time.sleep(0.01)
buf = b""

in_flight = []  # byte counts of lines not yet answered
oks = errors = 0
most = 0
asked = []  # times of '?' not yet answered
latency = []
last_status = ""
sent = 0
start = time.time()
next_ask = start


def answers():
    global buf, oks, errors, last_status
    buf += s.read(65536)
    while b"\n" in buf:
        line, buf = buf.split(b"\n", 1)
        line = line.strip().decode("ascii", "replace")
        if line.startswith("<"):
            if asked:
                latency.append((time.time() - asked.pop(0)) * 1000.0)
            last_status = line
        elif line == "ok" or line.startswith("error:"):
            if line != "ok":
                errors += 1
            oks += 1
            in_flight.pop(0)


while oks < len(lines):
    now = time.time()
    if now >= next_ask:
        s.write(b"?")
        asked.append(now)
        next_ask = now + 0.05
    while sent < len(lines) and sum(in_flight) + len(lines[sent]) + 1 <= RX:
        data = (lines[sent] + "\n").encode("ascii")
        s.write(data)
        in_flight.append(len(data))
        most = max(most, sum(in_flight))
        sent += 1
    answers()
    if now - start > 600:
        break
    select.select([s.fileno()], [], [], 0.002)
seconds = time.time() - start
# The last status answers.
end = time.time() + 1
while asked and time.time() < end:
    answers()
    time.sleep(0.005)
print(json.dumps({
    "lines": len(lines), "sent": sent, "answered": oks, "errors": errors,
    "seconds": seconds, "most_in_flight": most,
    "status_ms_max": max(latency) if latency else None,
    "status_ms_median": sorted(latency)[len(latency) // 2] if latency else None,
    "statuses": len(latency), "last_status": last_status,
}))
