"""Seeds for the fuzz harnesses of issue 46, written by writers outside uicfit: openpyxl
workbooks, json rows, stamps and numbers as text, and bundled decays as 16-bit samples."""
import csv
import json
import pathlib
import struct
import sys

corpus = pathlib.Path(sys.argv[1])
root = pathlib.Path(__file__).resolve().parents[2]
rows = [[float(c) for c in r] for r in list(csv.reader(open(root / "measurements/lat-empty-forced-01.csv"), delimiter=";"))[1:]][:300]
try:
    import openpyxl
    wb = openpyxl.Workbook()
    ws = wb.active
    ws.append(["Zeit", "Weg", "Kraft"])
    ws.append(["s", "mm", "kN"])
    for r in rows:
        ws.append(r)
    wb.save(corpus / "xlsx" / "seed.xlsx")
except ImportError:
    pass
(corpus / "json_rows" / "top.json").write_text(json.dumps([[r[0], r[1], r[2]] for r in rows]))
(corpus / "json_rows" / "keyed.json").write_text(json.dumps({"data": [{"t": r[0], "x": r[1], "F": r[2]} for r in rows[:50]]}))
for i, s in enumerate(["2026-11-03 09:41:17.250", "2026-11-03T09:41:17.250+01:00", "03.11.2026 09:41:17,250", "23:59:59.995",
                       "11.062,2", "11,062.2", "11 062,2", "+1,2E-03", "NaN", "OVL", "sample rate: 500 Hz", "dt = 0.002 s"]):
    (corpus / "stamp" / f"s{i}").write_text(s)
for name in ["lat-empty-decay-01", "lat-empty-forced-01"]:
    vals = [float(r[1]) for r in list(csv.reader(open(root / "measurements" / f"{name}.csv"), delimiter=";" if "forced" in name else ","))[1:]]
    kind = b"\x01" if "forced" in name else b"\x00"
    (corpus / "split" / name).write_bytes(kind + b"\xbe" + b"".join(struct.pack("<h", max(-32768, min(32767, int(v * 500)))) for v in vals[:3000]))
