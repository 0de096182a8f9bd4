"""Which effect passes and launch files compile for TeraScale (hd5870) and run on the Evergreen emulator with the
same buffers as PoCL: one row per distinct kernel build (source, kernel, defines), with the reason when not.
scripts/vliw_coverage.py writes the rows to effects/vliw_coverage.json and the table in docs/older-targets.md;
`gcnsim effects --json` carries them (docs/older-targets.md, "Coverage")."""
from __future__ import annotations

import json
import tomllib
from pathlib import Path

from gcnsim.errors import GcnsimError
from gcnsim.paths import REPO_ROOT, SHADERS_DIR

TARGET = "hd5870"
SIZE = "small"
COVERAGE_FILE = Path(__file__).with_name("vliw_coverage.json")
# known LLVM 16 r600 miscompiles the PoCL check exposes (the listing shows it): workload -> what is wrong
KNOWN_MISCOMPILES = {
    "launch:scratch": "LLVM 16 r600 miscompiles byte stores into a private char array kept in registers: each of "
                      "the four byte inserts into a dword starts from the dword's old value, so only the last "
                      "survives (`MOV * T34.X` four times in the listing)",
    "gi:runtime": "LLVM 16 r600 puts the albedo fetch (the TEX at CF 5) between the ALU_PUSH_BEFORE whose "
                  "PRED_SETNE_INT narrows the active mask to the non-sky pixels and its JUMP: the sky pixels, which "
                  "store that albedo, never fetch it (the emulator applies the mask where AMD's ISA guide does, "
                  "in the clause)",
}


def _reason(err: Exception) -> str:
    """The first line of an error, without this checkout's absolute path (the table is the same everywhere)."""
    text = " ".join(line.strip() for line in str(err).splitlines()[:3])
    return text.replace(f"{REPO_ROOT}/", "")[:300]


def _row(workload: str, source: Path, kernel: str, build: dict, launch, tolerance: dict) -> dict:
    from gcnsim.compile import compile_source
    from gcnsim.emu.check import compare_outputs, unorm_image_names
    from gcnsim.emu_vliw import emulate
    from gcnsim.pocl import run_launch
    row = {"workload": workload, "source": str(source.relative_to(SHADERS_DIR)), "kernel": kernel}
    try:
        (compiled,) = compile_source(source, TARGET, kernel=kernel, **build)
    except GcnsimError as err:
        return {**row, "compiles": False, "emulates": False, "reason": _reason(err)}
    row.update({"compiles": True, "slots_per_bundle": compiled.statistics.get("slots_per_bundle", 0.0),
                "gprs_128bit": int(compiled.statistics.get("gprs_128bit", 0))})
    try:
        run = emulate(compiled, launch)
        checks = compare_outputs(run.outputs, run_launch(source, launch, **build), "PoCL",
                                 unorm_image_names(launch), **tolerance)
    except GcnsimError as err:
        return {**row, "emulates": False, "reason": _reason(err)}
    bad = [c for c in checks if not c.ok]
    row["executed_bundles"] = run.streams.totals()["bundles"]
    if bad:
        reason = "; ".join(c.describe() for c in bad)[:200]
        known = KNOWN_MISCOMPILES.get(workload)
        return {**row, "emulates": False, "reason": f"{known} ({reason})" if known else f"differs from PoCL: {reason}"}
    return {**row, "emulates": True, "reason": ""}


def effect_rows(progress=None) -> list[dict]:
    from effects.registry import list_effects
    from effects.runner import build_settings, pass_launches, source_path
    rows, seen = [], {}
    for effect in list_effects():
        for variant in effect.variants:
            for spec, launch in pass_launches(effect.name, variant, SIZE):
                build = build_settings(spec)
                key = (spec.source, spec.kernel, json.dumps(build, sort_keys=True))
                if key in seen:
                    if variant not in seen[key]["variants"]:
                        seen[key]["variants"].append(variant)
                    continue
                tol = spec.tolerance
                row = _row(f"{effect.name}:{spec.name}", source_path(spec), spec.kernel, build, launch,
                           {"max_abs": tol.max_abs, "max_rel": tol.max_rel, "max_bad_fraction": tol.max_bad_fraction})
                row["variants"] = [variant]
                seen[key] = row
                rows.append(row)
                if progress:
                    progress(row)
    return rows


def launch_rows(progress=None) -> list[dict]:
    from gcnsim.launchfile import launch_defines, load_launch
    rows = []
    for path in sorted((SHADERS_DIR / "launches").glob("*.toml")):
        doc = tomllib.loads(path.read_text())
        source = SHADERS_DIR / doc.get("source", "")
        if source.suffix != ".cl":
            continue
        build = {"defines": launch_defines(path), "include_dirs": [str(SHADERS_DIR)]}
        try:
            launch = load_launch(path)
        except GcnsimError as err:
            rows.append({"workload": f"launch:{path.stem}", "source": str(source.relative_to(SHADERS_DIR)),
                         "kernel": doc.get("kernel", "?"), "compiles": False, "emulates": False,
                         "reason": _reason(err)})
            continue
        rows.append(_row(f"launch:{path.stem}", source, launch.kernel, build, launch, {}))
        if progress:
            progress(rows[-1])
    return rows


def summary(rows: list[dict]) -> dict:
    return {"rows": len(rows), "compile": sum(r["compiles"] for r in rows), "emulate": sum(r["emulates"] for r in rows)}


def coverage(progress=None) -> dict:
    effects, launches = effect_rows(progress), launch_rows(progress)
    return {"target": TARGET, "size": SIZE, "generated_by": "scripts/vliw_coverage.py",
            "effects": {"summary": summary(effects), "rows": effects},
            "launches": {"summary": summary(launches), "rows": launches}}


def stored() -> dict | None:
    """The coverage scripts/vliw_coverage.py last wrote, or None."""
    return json.loads(COVERAGE_FILE.read_text()) if COVERAGE_FILE.is_file() else None


def markdown(doc: dict) -> str:
    lines = []
    for part in ("effects", "launches"):
        s = doc[part]["summary"]
        lines += [f"{part.capitalize()} ({doc['target']}, size {doc['size']}): {s['compile']} of {s['rows']} kernel "
                  f"builds compile, {s['emulate']} run on the emulator with PoCL's buffers.", "",
                  "| workload | kernel | compiles | emulates = PoCL | slots/bundle | reason |", "|---|---|---|---|---|---|"]
        for r in doc[part]["rows"]:
            variants = f" ({', '.join(r['variants'])})" if r.get("variants") and r["variants"] != ["default"] else ""
            lines.append(f"| {r['workload']}{variants} | {r['kernel']} | {'yes' if r['compiles'] else 'no'} | "
                         f"{'yes' if r['emulates'] else 'no'} | {r.get('slots_per_bundle', '')} | "
                         f"{r['reason'].replace('|', '/')} |")
        lines.append("")
    return "\n".join(lines)

