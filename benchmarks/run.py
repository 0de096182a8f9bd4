"""`make bench`: runs every benchmarks/bench_*.py and benchmarks/calibration.py (each has main() -> dict of figures)
and prints their figures into benchmarks/results.json.
Full-size checks live here, not in `make test`. `benchmarks/run.py emulator startup` runs only the benchmarks whose
names contain one of the words and updates their entries in results.json, keeping the others."""
from __future__ import annotations

import importlib.util
import json
import sys
import time
from pathlib import Path


def main(names: list[str] | None = None) -> int:
    names = sys.argv[1:] if names is None else names
    failed = False
    here = Path(__file__).parent
    out = here / "results.json"
    results = json.loads(out.read_text()) if names and out.exists() else {}
    paths = sorted(here.glob("bench_*.py")) + [here / "calibration.py"]
    for path in [p for p in paths if not names or any(n in p.stem for n in names)]:
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[path.stem] = module      # dataclasses look their module up there (calibration.Row)
        spec.loader.exec_module(module)
        start = time.perf_counter()
        print(f"== {path.stem}", flush=True)
        try:
            figures = module.main()
        except Exception as err:  # a failing benchmark is reported, the others still run
            print(f"   FAILED: {type(err).__name__}: {err}", flush=True)
            failed = True
            continue
        figures = dict(figures or {})
        figures["wall_seconds"] = round(time.perf_counter() - start, 2)
        results[path.stem] = figures
        for key, value in figures.items():
            print(f"   {key}: {value}", flush=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
