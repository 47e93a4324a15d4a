# Issue 24.8: `suelo station --mosaic`: a PNG whose suelo-mosaic chunk nests
# JSON 3 M levels deep segfaulted at start; a 50000 x 50000 PNG, 0 x 0, no
# IDAT, a bad CRC and m_per_px 5e-324 were accepted and served.
# Each must be refused at start: exit non-zero (never a signal), a reason
# naming the file. The station listens on loopback only (free ports).
source "$PROBE_LIB"
py=$(command -v /usr/bin/python3 || command -v python3) || fail "no python3 to craft PNGs with"
cat >"$WORK/craft.py" <<'PY'
import json, struct, sys, zlib

def chunk(kind, data, bad_crc=False):
    crc = zlib.crc32(kind + data) & 0xffffffff
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc ^ bad_crc)

def png(w, h, text, idat=True, bad_crc="", rows=None):
    """An RGB PNG of w x h whose rows (`rows` of them) are all grey."""
    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    out += chunk(b"tEXt", b"suelo-mosaic\0" + text.encode(), bad_crc == "tEXt")
    if idat:
        raw = (b"\0" + b"\x80" * (3 * w)) * (h if rows is None else rows)
        out += chunk(b"IDAT", zlib.compress(raw), bad_crc == "IDAT")
    return out + chunk(b"IEND", b"")

def placement(w, h, m_per_px=0.0001):
    return json.dumps({"top_x_m": 0.01, "left_y_m": 0.02, "m_per_px": m_per_px,
                       "width": w, "height": h})

cases = {
    "good": png(32, 24, placement(32, 24)),
    "deep-json": png(32, 24, "{\"top_x_m\":" + "[" * 3000000 + "]" * 3000000 + "}"),
    "deep-json-short": png(32, 24, "[" * 2000 + "]" * 2000),
    "50000x50000": png(50000, 50000, placement(50000, 50000), rows=1),
    "0x0": png(0, 0, placement(0, 0), rows=0),
    "no-idat": png(32, 24, placement(32, 24), idat=False),
    "bad-crc": png(32, 24, placement(32, 24), bad_crc="IDAT"),
    "bad-crc-chunk": png(32, 24, placement(32, 24), bad_crc="tEXt"),
    "tiny-m-per-px": png(32, 24, placement(32, 24, 5e-324)),
}
for name, data in cases.items():
    with open("%s/%s.png" % (sys.argv[1], name), "wb") as f:
        f.write(data)
PY
"$py" "$WORK/craft.py" "$WORK" || fail "could not craft the PNGs"
station=("$SUELO" station --listen 127.0.0.1:0 --http 127.0.0.1:0 --duration 0.5 --mosaic)
# The control: a good mosaic is served (else the refusals below prove nothing).
run_bounded "$PROBE_TIMEOUT" "${station[@]}" "$WORK/good.png" >"$WORK/out" 2>"$WORK/err" ||
  fail "a good mosaic was refused: $(cat "$WORK/err")"
for bad in deep-json deep-json-short 50000x50000 0x0 no-idat bad-crc bad-crc-chunk tiny-m-per-px; do
  expect_refused "${station[@]}" "$WORK/$bad.png"
  grep -q "$WORK/$bad.png: " "$WORK/err" || fail "$bad.png refused without naming it: $(cat "$WORK/err")"
  echo "$bad: $(cat "$WORK/err")"
done
exit 0
