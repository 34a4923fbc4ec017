"""Write the decimated copies of the UTFSM MR-damper records that the tests ship (tests/data/mr-damper-utfsm).

Every k-th line of each raw file is copied unchanged (the first line kept), so that the copy is in the
raw format and each kept line is byte for byte the original's. The factor per excitation keeps about 40 to
200 samples per cycle (see PROVENANCE.md there).

    python tools/decimate_records.py ../shared/data/mr-damper-utfsm tests/data/mr-damper-utfsm
"""

from __future__ import annotations

import sys
from pathlib import Path

#: excitation (file-name prefix) -> keep every k-th line
FACTORS = {"2mm5Hz": 1, "5mm3Hz": 5, "10mm1Hz": 10, "25mm0x1Hz": 10, "25mm0x25Hz": 5, "25mm0x5Hz": 5}


def main(src: str, dst: str) -> None:
    out = Path(dst)
    out.mkdir(parents=True, exist_ok=True)
    for f in sorted(Path(src).glob("*.txt")):
        prefix = f.name.split("Hz")[0] + "Hz"
        k = FACTORS[prefix]
        lines = f.read_bytes().splitlines(keepends=True)  # bytes: the CRLF line ends are kept
        (out / f.name).write_bytes(b"".join(lines[::k]))
        print(f"{f.name}: {len(lines)} -> {len(lines[::k])} lines (every {k})")


if __name__ == "__main__":
    main(*sys.argv[1:3])
