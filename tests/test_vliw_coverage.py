"""The TeraScale coverage table is generated (scripts/vliw_coverage.py), not typed: the docs table is the stored
JSON rendered, its compile column agrees with the compiler today, and `gcnsim effects --json` carries it."""
from __future__ import annotations

import json

from effects.vliw_coverage import COVERAGE_FILE, markdown, stored
from gcnsim.compile import compile_source
from gcnsim.errors import GcnsimError
from gcnsim.paths import REPO_ROOT, SHADERS_DIR

DOC = REPO_ROOT / "docs" / "older-targets.md"


def test_docs_table_is_the_stored_coverage_rendered():
    doc = stored()
    assert doc is not None, f"{COVERAGE_FILE} is missing: run scripts/vliw_coverage.py"
    assert markdown(doc) in DOC.read_text(), "docs/older-targets.md is stale: run scripts/vliw_coverage.py"
    effects = doc["effects"]["summary"]
    assert effects["rows"] == len(doc["effects"]["rows"]) and effects["emulate"] <= effects["compile"]


def test_compile_column_matches_the_compiler():
    doc = stored()
    seen = set()
    for row in doc["effects"]["rows"]:
        if "default" not in row.get("variants", []) or (row["source"], row["kernel"]) in seen:
            continue
        seen.add((row["source"], row["kernel"]))
        try:
            compile_source(SHADERS_DIR / row["source"], "hd5870", kernel=row["kernel"],
                           include_dirs=(str(SHADERS_DIR),))
            compiles = True
        except GcnsimError:
            compiles = False
        assert compiles == row["compiles"], row["workload"]
    assert len(seen) >= 10


def test_effects_json_carries_the_coverage(run_cli):
    code, out, _ = run_cli(["effects", "--json"])
    assert code == 0
    coverage = json.loads(out)["vliw_coverage"]
    assert coverage["target"] == "hd5870" and coverage["effects"]["rows"]
