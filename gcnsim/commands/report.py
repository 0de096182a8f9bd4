"""gcnsim report [--out DIR]: the optimisation review of the whole suite (the main job, `make report`)."""
from __future__ import annotations

from pathlib import Path

from ..errors import BadInput
from .progress import counter


def add_arguments(parser) -> None:
    parser.add_argument("--out", default="reports", help="output folder (default: reports)")
    parser.add_argument("--targets", help="comma-separated targets (default: the console targets)")
    parser.add_argument("--jobs", type=int, help="parallel processes (default: all cores)")
    parser.add_argument("--size", default="full", help="effects' scene size: full (default) or small")
    parser.add_argument("--sensitivity-size", default="small",
                        help="scene size of the +-50%% guess sweep (default: small; it re-times each pair 37 times)")
    parser.add_argument("--cu-sample", type=int, default=2, metavar="K",
                        help="the default variants on targets no gate or lesson reads (ps4-pro, xb1x) simulate K CUs "
                             "with a proportional L2/DRAM share (default 2; 0 = every CU); the review prints the "
                             "check. Gate and lesson numbers always simulate every CU")
    parser.add_argument("--static-only", action="store_true",
                        help="occupancy and PoCL images only: no emulation, timing or lessons")


def run(args) -> int:
    from ..report.review import CONSOLE_TARGETS, ReviewOptions, write_review
    from ..targets import load_target
    from .review_data import gather_review
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as err:
        raise BadInput(f"--out {out}: cannot write there ({err.strerror})") from None
    targets = tuple(t.strip() for t in args.targets.split(",")) if args.targets else CONSOLE_TARGETS
    for name in targets:
        load_target(name)  # unknown names: BadInput listing the valid ones
    if args.cu_sample < 0:
        raise BadInput(f"--cu-sample must be 0 (every CU) or a CU count, got {args.cu_sample}")
    if args.jobs is not None and args.jobs < 1:
        raise BadInput(f"--jobs must be at least 1, got {args.jobs}")
    for size in (args.size, args.sensitivity_size):
        if size not in ("small", "full"):
            raise BadInput(f"unknown size '{size}'; valid sizes: small, full")
    options = ReviewOptions(out_dir=out, targets=targets, jobs=args.jobs, size=args.size,
                            sensitivity_size=args.sensitivity_size, timing=not args.static_only,
                            cu_sample=args.cu_sample or None)
    stats: dict = {}
    index = write_review(options, gather_review(options, progress=_progress(), stats=stats))
    _print_stats(stats)
    print(f"wrote {index}")
    return 0


def _print_stats(stats: dict) -> None:
    """Each stage's wall time and what came from the workload cache (stderr: no file depends on them)."""
    import sys

    from . import progress
    if progress.QUIET or not stats:
        return
    for name, s in stats.items():
        reused = f", {s.cache.hits}/{s.cache.asked} results from the cache" if s.cache else ""
        print(f"stage {name}: {s.seconds:.1f} s{reused}", file=sys.stderr)


def _progress():
    """A bar per stage of the review (compile, PoCL, emulate + simulate, sensitivity), on a terminal only."""
    if counter("probe") is None:
        return None
    bars = {}

    def update(stage: str, done: int, total: int) -> None:
        if stage not in bars:
            bars[stage] = counter(stage)
        bars[stage](done, total)
    return update
