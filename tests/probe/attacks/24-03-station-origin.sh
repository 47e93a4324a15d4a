# Issue 24.3: any web page could drive the robot: the station's WebSocket
# took a handshake with Origin: http://evil.example, and `{"type":5}`,
# `"x":"1"`, `"x":null` or `"r":[1]` each aborted it (rc 134).
# The station runs on loopback only (the page and telemetry on free ports,
# commands to 127.0.0.1:9, where nothing listens), for at most 60 s.
source "$PROBE_LIB"
py=$(command -v /usr/bin/python3 || command -v python3) || fail "no python3 to knock with"
"$SUELO" keygen "$WORK/key" >/dev/null || fail "suelo keygen"
timeout -k 5 60 "$SUELO" station --listen 127.0.0.1:0 --http 127.0.0.1:0 --key "$WORK/key" \
  --robot 127.0.0.1:9 --duration 60 >"$WORK/station.out" 2>"$WORK/station.err" &
station=$!
trap 'kill "$station" 2>/dev/null; wait "$station" 2>/dev/null' EXIT
for _ in $(seq 100); do
  grep -q '^suelo station: http://127.0.0.1:' "$WORK/station.out" && break
  kill -0 "$station" 2>/dev/null || fail "the station did not start: $(cat "$WORK/station.err")"
  sleep 0.1
done
port=$(sed -n 's|^suelo station: http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$WORK/station.out")
[ -n "$port" ] || fail "no banner from the station"

# The attacker's page and the station's own, from the standard library only.
cat >"$WORK/knock.py" <<'PY'
import base64, json, os, socket, struct, sys, time

port = int(sys.argv[1])
own = "http://127.0.0.1:%d" % port

def handshake(origin, protocol="suelo"):
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    req = ("GET /ws HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nUpgrade: websocket\r\n"
           "Connection: Upgrade\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: %s\r\n"
           % (port, base64.b64encode(os.urandom(16)).decode()))
    if protocol:
        req += "Sec-WebSocket-Protocol: %s\r\n" % protocol
    if origin:
        req += "Origin: %s\r\n" % origin
    s.sendall((req + "\r\n").encode())
    reply = b""
    try:
        while b"\r\n\r\n" not in reply:
            chunk = s.recv(4096)
            if not chunk:
                break
            reply += chunk
    except OSError:
        pass
    return s, reply.split(b"\r\n", 1)[0].decode(errors="replace")

def send_text(s, text):
    data, mask = text.encode(), os.urandom(4)
    head = bytes([0x81, 0x80 | len(data)]) if len(data) < 126 else \
        bytes([0x81, 0x80 | 126]) + struct.pack(">H", len(data))
    try:
        s.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))
    except OSError:
        pass  # a refused connection may be closed already

def recv_exact(s, n):
    b = b""
    while len(b) < n:
        chunk = s.recv(n - len(b))
        if not chunk:
            raise EOFError("the station closed the connection")
        b += chunk
    return b

def next_link(s, seconds):
    """The station's next "link" message (sent every 500 ms)."""
    until = time.time() + seconds
    while time.time() < until:
        b0, b1 = recv_exact(s, 2)
        n = b1 & 0x7f
        if n == 126:
            n = struct.unpack(">H", recv_exact(s, 2))[0]
        elif n == 127:
            n = struct.unpack(">Q", recv_exact(s, 8))[0]
        payload = recv_exact(s, n)
        if b0 & 0x0f == 1:
            m = json.loads(payload)
            if m.get("type") == "link":
                return m
    raise TimeoutError("no link message")

bad = 0
for origin, protocol in [("http://evil.example", "suelo"), (None, "suelo"),
                         ("http://evil.example:%d" % port, "suelo"),
                         ("http://evil.example", None), ("http://evil.example", "http")]:
    s, status = handshake(origin, protocol)
    print("Origin %s, protocol %s: %s" % (origin, protocol, status or "(closed)"))
    if " 101 " in status + " ":
        bad += 1
        print("came back: the handshake with Origin %s was accepted" % origin)
    send_text(s, '{"type":"drive","x":1,"r":0}')  # whatever it said, try to drive
    s.close()

s, status = handshake(own)
if " 101 " not in status + " ":
    sys.exit("the station's own origin was refused: %s" % status)
frames = ['{"type":5}', '{"type":"drive","x":"1"}', '{"type":"drive","x":null}',
          '{"type":"drive","r":[1]}']
for f in frames:
    send_text(s, f)
time.sleep(0.7)
try:
    link = next_link(s, 3)
except (EOFError, OSError) as e:
    sys.exit("came back: after the malformed frames: %s" % e)
print("link: commands %s, refused frames %s, refused handshakes %s"
      % (link["commands"], link["refused_frames"], link["refused_handshakes"]))
if link["commands"] != 0 or link["command_errors"] != 0:
    bad += 1
    print("came back: the station sent (or tried to send) drive commands")
if link["refused_frames"] < len(frames):
    bad += 1
    print("came back: malformed frames were not refused")
sys.exit(1 if bad else 0)
PY
run_bounded 30 "$py" "$WORK/knock.py" "$port" || fail "the WebSocket attack (above)"
kill -0 "$station" 2>/dev/null || fail "the station died of the frames: $(tail -3 "$WORK/station.err")"
kill -TERM "$station"
wait "$station"
rc=$?
trap - EXIT
[ $rc -eq 0 ] || fail "the station exited $rc after the attack"
grep -q 'WebSocket refused: a foreign Origin' "$WORK/station.err" || fail "no refusal logged"
exit 0
