"""gcnsim simulate on a TeraScale target (hd5870): the Evergreen emulator (gcnsim.emu_vliw) runs the kernel or the
effect's passes, --check compares every buffer with PoCL, and the output gives the executed clause and bundle
counts. No clause timing model exists yet (part 2): the output says so instead of predicting milliseconds."""
from __future__ import annotations

from pathlib import Path

from gcnsim.compile import compile_source, options_from_args
from gcnsim.errors import BadInput

NO_TIMING = "no timing model for TeraScale yet: functional result and executed clause counts only"


def simulate_vliw(args, target) -> dict:
    if args.timeline or args.annotate:
        raise BadInput(f"--timeline and --annotate need a timing model, which {target.name} (TeraScale) does not "
                       f"have yet; drop them")
    if args.launch is not None or Path(args.source).suffix:
        return _source(args, target)
    return _effect(args, target)


def _source(args, target) -> dict:
    from gcnsim.launchfile import launch_defines, load_launch
    if args.launch is None:
        raise BadInput(f"{args.source}: simulating a source file needs --launch FILE.toml (docs/emulator.md)")
    if Path(args.source).suffix.lower() != ".cl":
        raise BadInput(f"{args.source}: on {target.name} the emulator runs OpenCL C kernels (.cl) only; GLSL/HLSL "
                       f"go through RADV, which has no TeraScale back end")
    launch = load_launch(args.launch)
    options = options_from_args(args)
    if options.kernel and options.kernel != launch.kernel:
        raise BadInput(f"--kernel {options.kernel} differs from the launch file's kernel {launch.kernel}")
    defines = {**launch_defines(args.launch), **dict(options.defines)}
    kernel = compile_source(args.source, target, kernel=launch.kernel, defines=defines,
                            include_dirs=options.include_dirs, denormals=options.denormals)[0]
    from gcnsim.launch_check import check_launch
    check_launch(kernel, launch, str(args.launch))          # before anything runs: exit 2 naming the argument
    reference = None
    if args.check:
        from gcnsim.pocl import run_launch
        reference = lambda: run_launch(args.source, launch, defines=defines,  # noqa: E731
                                       include_dirs=options.include_dirs)
    doc = {"source": str(args.source), "launch": str(args.launch), "target": target.name, "reference": "PoCL"}
    doc.update(dispatch_vliw(kernel, launch, args, reference))
    return doc


def _effect(args, target) -> dict:
    from effects.runner import build_settings, source_path
    from .simulate import effect_passes
    effect, variant, pairs = effect_passes(args)
    options = options_from_args(args)
    passes = []
    for spec, launch in pairs:
        path, settings = source_path(spec), build_settings(spec)
        kernel = compile_source(path, target, kernel=spec.kernel, denormals=options.denormals, **settings)[0]
        reference = None
        if args.check:
            from gcnsim.pocl import run_launch
            reference = (lambda p=path, l=launch, s=settings: run_launch(p, l, **s))
        tol = spec.tolerance
        entry = {"pass": spec.name, "source": str(spec.source), "math": spec.math}
        entry.update(dispatch_vliw(kernel, launch, args, reference, max_abs=tol.max_abs, max_rel=tol.max_rel,
                                   max_bad_fraction=tol.max_bad_fraction))
        passes.append(entry)
    return {"effect": effect.name, "variant": variant, "size": args.size, "target": target.name, "passes": passes,
            "timing": NO_TIMING}


def dispatch_vliw(kernel, launch, args, reference, **tolerance) -> dict:
    from gcnsim.emu.check import compare_outputs, unorm_image_names
    from gcnsim.emu_vliw import emulate
    from .progress import counter
    run = emulate(kernel, launch, max_bundles=args.max_instructions,
                  progress=counter(f"emulating {kernel.name} on Evergreen (work-groups)"))
    totals = run.streams.totals()
    entry = {"kernel": kernel.name, "generation": "terascale", "mcpu": kernel.mcpu,
             "global": list(launch.global_size), "local": list(launch.local_size), "waves": totals["waves"],
             "gprs_128bit": int(kernel.statistics.get("gprs_128bit", 0)), "lds_bytes": kernel.lds_bytes,
             "executed": {**totals, "cf_instructions": run.counts["cf_instructions"]}, "timing": NO_TIMING}
    if reference is None:
        entry["check"], entry["buffers"] = "skipped", []
        return entry
    checks = compare_outputs(run.outputs, reference(), "PoCL", unorm_image_names(launch), **tolerance)
    entry["check"] = "pass" if all(c.ok for c in checks) else "fail"
    entry["buffers"] = [{"name": c.name, "ok": c.ok, "elements": c.elements, "mismatches": c.mismatches,
                         "first_index": c.first_index, "emulator": c.emulator_value, "pocl": c.pocl_value,
                         "max_ulps": c.max_ulps, "summary": c.describe()} for c in checks]
    return entry


def render_vliw(doc: dict) -> str:
    def line(entry: dict) -> str:
        ex = entry["executed"]
        return (f"terascale ({entry['mcpu']}), {entry['waves']} wavefronts: {ex['clauses']} clauses "
                f"({ex['alu_clauses']} ALU, {ex['fetch_clauses']} fetch, {ex['export_clauses']} export), "
                f"{ex['bundles']} bundles, {ex['slots_filled']} slots filled ({ex['slots_per_bundle']} of 5 per "
                f"bundle), {ex['fetches']} fetch instructions; check vs PoCL: {entry['check']}")
    if "passes" in doc:
        lines = [f"{doc['effect']} ({doc['variant']}, {doc['size']}) on {doc['target']}:"]
        for entry in doc["passes"]:
            lines.append(f"  {entry['pass']}: " + line(entry))
            lines += [f"      {b['summary']}" for b in entry["buffers"] if not b["ok"]]
        return "\n".join(lines + [f"  ({NO_TIMING})"])
    lines = [f"{doc['kernel']} ({doc['source']}) on {doc['target']}: " + line(doc)]
    lines += [f"  {b['summary']}" for b in doc["buffers"]]
    return "\n".join(lines + [f"  ({NO_TIMING})"])
