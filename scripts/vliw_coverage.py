"""Regenerate the TeraScale coverage: every effect pass (each distinct build over all variants) and every OpenCL
launch file, compiled for hd5870 and run on the Evergreen emulator against PoCL at size small. Writes
effects/vliw_coverage.json and the table between the coverage markers of docs/older-targets.md.
    .venv/bin/python scripts/vliw_coverage.py            # a few minutes on 2 cores"""
from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from effects.vliw_coverage import COVERAGE_FILE, coverage, markdown  # noqa: E402
from gcnsim.paths import REPO_ROOT  # noqa: E402

DOC = REPO_ROOT / "docs" / "older-targets.md"
START, END = "<!-- vliw-coverage:start (scripts/vliw_coverage.py) -->", "<!-- vliw-coverage:end -->"


def main() -> int:
    doc = coverage(progress=lambda r: print(f"{r['workload']}: compiles {r['compiles']}, emulates {r['emulates']}",
                                            file=sys.stderr))
    COVERAGE_FILE.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
    text = DOC.read_text()
    head, _, rest = text.partition(START)
    _, _, tail = rest.partition(END)
    DOC.write_text(f"{head}{START}\n{markdown(doc)}{END}{tail}")
    for part in ("effects", "launches"):
        print(part, doc[part]["summary"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
