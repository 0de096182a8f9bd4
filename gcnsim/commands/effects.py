"""`gcnsim effects [--json]`: every effect, its passes (names used in EFFECT:PASS) and its variants."""
from __future__ import annotations

from gcnsim.jsonout import dumps, envelope


def add_arguments(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON document")


def effect_rows() -> list[dict]:
    from effects.registry import list_effects
    return [{"effect": e.name, "description": e.description, "passes": list(e.passes),
             "variants": dict(e.variants), "exclusive": [list(g) for g in e.exclusive], "sizes": list(e.sizes)}
            for e in list_effects()]


def run(args) -> int:
    rows = effect_rows()
    if args.json:
        from effects.vliw_coverage import stored
        # TeraScale coverage (kernel x compiles x emulates), as scripts/vliw_coverage.py last generated it
        print(dumps(envelope({"effects": rows, "vliw_coverage": stored()})))
        return 0
    for row in rows:
        print(f"{row['effect']}: {row['description']}")
        print(f"  passes:   {', '.join(row['passes'])}")
        width = max(len(v) for v in row["variants"])
        for name, text in row["variants"].items():
            print(f"  variant   {name:<{width}}  {text}")
        print()
    return 0
