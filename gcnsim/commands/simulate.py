"""gcnsim simulate: emulate a kernel (SOURCE --launch FILE.toml) or an effect's passes (EFFECT[:PASS]) on the GCN
ISA emulator, optionally check every buffer against PoCL, and report the dispatch."""
from __future__ import annotations

import sys
from pathlib import Path

from gcnsim.compile import add_compile_arguments, compile_source, options_from_args
from gcnsim.errors import BadInput, KernelFailure
from gcnsim.jsonout import dumps, envelope
from gcnsim.targets import GCN_GENERATIONS, load_target, parse_set_options, target_config, with_overrides

SHADER_SUFFIXES = (".comp", ".glsl", ".hlsl", ".fx")      # through RADV; checked against lavapipe


def add_arguments(parser) -> None:
    parser.add_argument("source", help="OpenCL C file or GLSL/HLSL compute shader (with --launch), or EFFECT[:PASS] "
                                       "(see `gcnsim effects`)")
    parser.add_argument("--launch", default=None, help="launch file (TOML) for a SOURCE (docs/emulator.md)")
    add_compile_arguments(parser)
    parser.add_argument("--variant", default="default", help="effect variant ('+' combines)")
    parser.add_argument("--size", default="full", help="effect scene size: small | full (default full)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a target parameter (repeatable)")
    parser.add_argument("--check", action="store_true",
                        help="also run on the reference (PoCL; lavapipe for GLSL/HLSL) and compare every buffer")
    parser.add_argument("--max-instructions", type=int, default=None, metavar="N",
                        help="per-wave instruction budget before a wave counts as runaway (default 1,000,000)")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument("--timeline", metavar="FILE.png", help="plot waves resident per SIMD over time + stall stack")
    parser.add_argument("--annotate", action="store_true",
                        help="print the ISA listing with issue counts, stall cycles and why, live registers")
    parser.add_argument("--no-timing", action="store_true", help="emulate (and --check) only: no timing model")


def run(args) -> int:
    target = with_overrides(load_target(args.target), parse_set_options(args.overrides))
    generation = str(getattr(target, "generation", ""))
    if generation == "terascale":
        return _run_vliw(args, target)
    if generation not in GCN_GENERATIONS:
        raise BadInput(f"target {target.name} is {generation or 'of unknown generation'}; the emulator runs GFX6-GFX9 "
                       f"GCN code ({', '.join(GCN_GENERATIONS)}): use e.g. --target ps4, hd7970 or r9-nano")
    if args.max_instructions is not None and args.max_instructions <= 0:
        raise BadInput(f"--max-instructions {args.max_instructions}: give a positive instruction count")
    if args.timeline:
        from .outputs import check_output_file
        check_output_file(args.timeline, "--timeline", create_folder=False)
    if args.no_timing and (args.timeline or args.annotate):
        raise BadInput("--timeline and --annotate need the timing model: drop --no-timing")
    if args.launch is not None or Path(args.source).suffix:
        doc = _simulate_source(args, target)
        failed = doc["check"] == "fail"
    else:
        doc = _simulate_effect(args, target)
        failed = any(p["check"] == "fail" for p in doc["passes"])
    doc = envelope(doc, target_config=target_config(target))
    print(dumps(_without_wall_clock(doc)) if args.json else _render(doc))
    if failed:
        ref = doc.get("reference", "PoCL")
        raise KernelFailure(f"--check: the emulator's buffers differ from {ref}'s (see above)") if not args.json \
            else KernelFailure(f"--check failed: the emulator's buffers differ from {ref}'s")
    return 0


def _run_vliw(args, target) -> int:
    """TeraScale (hd5870): the Evergreen emulator, no timing model yet (gcnsim/commands/simulate_vliw.py)."""
    from gcnsim.compile.terascale import libclc_for
    from .simulate_vliw import render_vliw, simulate_vliw
    if not libclc_for(target.mcpu).exists():
        raise BadInput(f"target {target.name} (mcpu {target.mcpu}) has no OpenCL C compiler here, so nothing to "
                       f"emulate; use hd5870")
    if args.max_instructions is not None and args.max_instructions <= 0:
        raise BadInput(f"--max-instructions {args.max_instructions}: give a positive instruction count")
    doc = simulate_vliw(args, target)
    failed = any(p["check"] == "fail" for p in doc.get("passes", [doc]))
    doc = envelope(doc, target_config=target_config(target))
    print(dumps(doc) if args.json else render_vliw(doc))
    if failed:
        raise KernelFailure("--check failed: the Evergreen emulator's buffers differ from PoCL's")
    return 0


def _simulate_source(args, target) -> dict:
    from gcnsim.launchfile import launch_defines, load_launch

    if args.launch is None:
        raise BadInput(f"{args.source}: simulating a source file needs --launch FILE.toml (docs/emulator.md)")
    options = options_from_args(args)
    language = _language(args.source, options.language)
    shader = language != "opencl"
    launch = load_launch(args.launch)
    if options.debug_info and shader:
        from gcnsim.commands.compile import NO_SHADER_LINES
        print(NO_SHADER_LINES, file=sys.stderr)
    if options.kernel and options.kernel != launch.kernel:
        raise BadInput(f"--kernel {options.kernel} differs from the launch file's kernel {launch.kernel}")
    defines = {**launch_defines(args.launch), **dict(options.defines)}     # -D overrides the launch file's
    kernel = compile_source(args.source, target, kernel=launch.kernel, defines=defines,
                            include_dirs=options.include_dirs, denormals=options.denormals,
                            compiler=options.compiler, debug_info=options.debug_info, language=options.language,
                            strict=options.strict, shifts=options.shifts)[0]
    from gcnsim.launch_check import check_launch
    check_launch(kernel, launch, str(args.launch))          # before anything runs: exit 2 naming the argument
    reference = None
    if args.check and shader:                # the kernel's own SPIR-V: its defines, includes and shifts
        from gcnsim import lavapipe
        lavapipe.check_reference(kernel, launch)     # what lavapipe cannot compare: exit 2 before the work
        reference = lambda: lavapipe.run_launch(kernel, launch)  # noqa: E731
    elif args.check:
        from gcnsim.pocl import run_launch
        reference = lambda: run_launch(args.source, launch, defines=defines,  # noqa: E731
                                       include_dirs=options.include_dirs)
    doc = {"source": str(args.source), "launch": str(args.launch), "target": target.name,
           "reference": "lavapipe" if shader else "PoCL"}
    entry = _dispatch(kernel, launch, target, args, reference, reference_name=doc["reference"])
    timing_input = entry.pop("_timing_input")
    doc.update(entry)
    if not args.no_timing:
        doc.update(_timing(*timing_input, target, args))
    return doc


def _language(source: str, given: str | None) -> str:
    """opencl | glsl | hlsl by `--lang` or the suffix; anything else is exit 2 saying what runs."""
    from gcnsim.compile import source_language
    try:
        return source_language(source, given)
    except BadInput:
        raise BadInput(f"{source}: the emulator runs OpenCL C kernels (.cl) and GLSL/HLSL compute shaders "
                       f"({', '.join(SHADER_SUFFIXES)}, or any file with --lang glsl|hlsl)") from None


def effect_passes(args):
    """EFFECT[:PASS] of `args.source` with --variant and --size: (effect, variant, [(pass spec, launch)]);
    an unknown pass is exit 2 naming the passes there are."""
    from effects.registry import get_effect
    from effects.runner import pass_launches

    name, _, pass_name = args.source.partition(":")
    effect = get_effect(name)
    variant, _ = effect.parse_variant(args.variant)
    effect.check_size(args.size)
    pairs = pass_launches(effect.name, variant, args.size)
    if pass_name:
        pairs = [(s, l) for s, l in pairs if s.name == pass_name]
        if not pairs:
            names = ", ".join(s.name for s, _ in pass_launches(effect.name, variant, args.size))
            raise BadInput(f"effect {effect.name} (variant {variant}) has no pass '{pass_name}'; passes: {names}")
    return effect, variant, pairs


def _simulate_effect(args, target) -> dict:
    from effects.runner import build_settings, source_path

    effect, variant, pairs = effect_passes(args)
    options = options_from_args(args)
    passes = []
    for spec, launch in pairs:
        path = source_path(spec)
        settings = build_settings(spec)
        kernel = compile_source(path, target, kernel=spec.kernel, denormals=options.denormals, **settings)[0]
        reference = None
        if args.check:
            from gcnsim.pocl import run_launch
            reference = (lambda p=path, l=launch, s=settings: run_launch(p, l, **s))
        entry = {"pass": spec.name, "source": str(spec.source), "math": spec.math}
        tol = spec.tolerance
        entry.update(_dispatch(kernel, launch, target, args, reference, max_abs=tol.max_abs, max_rel=tol.max_rel,
                               max_bad_fraction=tol.max_bad_fraction))
        passes.append(entry)
    doc = {"effect": effect.name, "variant": variant, "size": args.size, "target": target.name, "passes": passes}
    if getattr(target, "esram", None) is not None:        # Xbox One: which surfaces the effect keeps in ESRAM
        from effects import esram
        doc["memory_plan"] = esram.describe(effect.plan(variant, args.size), target.name)
    inputs = [entry.pop("_timing_input") for entry in passes]
    if not args.no_timing:
        if len(passes) == 1:
            passes[0].update(_timing(*inputs[0], target, args))
        else:
            doc.update(_effect_timing(passes, inputs, target, args))
    return doc


def _dispatch(kernel, launch, target, args, reference, reference_name: str = "PoCL", **tolerance) -> dict:
    """Emulate one dispatch (and check it against PoCL when `reference` is given)."""
    from gcnsim.emu import DEFAULT_MAX_INSTRUCTIONS, emulate
    from gcnsim.emu.check import compare_outputs, small_float_image_names, unorm_image_names
    from gcnsim.isa import program_from_kernel

    program = program_from_kernel(kernel)
    budget = args.max_instructions or DEFAULT_MAX_INSTRUCTIONS
    result = emulate(kernel, launch, program, max_instructions=budget, progress=_progress_bar(kernel.name))
    entry = {"kernel": kernel.name, "generation": program.generation, "mcpu": kernel.mcpu,
             "global": list(launch.global_size), "local": list(launch.local_size),
             "workgroups": int(result.waves // max(1, result.trace.waves_per_group if result.trace else 1)),
             "waves": result.waves, "wave_instructions": result.wave_instructions,
             "emulation_seconds": round(result.seconds, 3), "vgprs": kernel.vgprs, "sgprs": kernel.sgprs,
             "lds_bytes": kernel.lds_bytes}
    if result.trace is not None:
        from gcnsim.emu.trace_stats import dynamic_mix
        entry.update(dynamic_mix(result.trace, program))
    if reference is None:
        entry["check"] = "skipped"
        entry["buffers"] = []
    else:
        checks = compare_outputs(result.outputs, reference(), reference_name, unorm_image_names(launch),
                                 small_float_image_names(launch) if reference_name == "lavapipe" else (), **tolerance)
        entry["check"] = "pass" if all(c.ok for c in checks) else "fail"
        entry["buffers"] = [{"name": c.name, "ok": c.ok, "elements": c.elements, "mismatches": c.mismatches,
                             "first_index": c.first_index, "emulator": c.emulator_value, "pocl": c.pocl_value,
                             "max_ulps": c.max_ulps, "summary": c.describe()} for c in checks]
    entry["_timing_input"] = (result.trace, program, kernel, launch)
    return entry


def _timing(trace, program, kernel, launch, target, args) -> dict:
    """One dispatch on the timing model (from the result cache when nothing changed)."""
    from gcnsim.api import time_trace
    result = time_trace(trace, program, kernel, launch, target, progress=sys.stderr.isatty())
    _views(result, program, args)
    return _labelled(result.summary())


def _effect_timing(passes: list[dict], inputs: list[tuple], target, args) -> dict:
    """The passes back to back: per-pass times from the sequence, and the total with the cost between dispatches
    (drain, cache actions, launch)."""
    from gcnsim.timing import simulate_sequence
    sequence = simulate_sequence([(t, p, k) for t, p, k, _ in inputs], target, names=[e["pass"] for e in passes],
                                 progress=sys.stderr.isatty())
    for entry, step, (_, program, _, _) in zip(passes, sequence.passes, inputs):
        entry.update(_labelled(step.result.summary()))
        entry["gap_cycles"] = step.gap_cycles
    slowest = max(range(len(passes)), key=lambda i: sequence.passes[i].result.cycles)
    _views(sequence.passes[slowest].result, inputs[slowest][1], args)
    return {"total_ms": sequence.total_ms, "total_cycles": sequence.total_cycles,
            "pass_sum_ms": sequence.pass_sum_ms}


def _labelled(summary: dict) -> dict:
    """One document, two register counts: the top-level `vgprs`/`sgprs`/`lds_bytes` are the compiler's figures;
    the timing model's `resources` (rounded up to the allocation granules, what a wave reserves) are `allocated`."""
    summary = dict(summary)
    summary["allocated"] = summary.pop("resources")
    return summary


def _views(result, program, args) -> None:
    """--timeline and --annotate (an effect shows its slowest pass). The listing goes to stderr with --json."""
    if args.timeline:
        from gcnsim.timing import plot_timeline
        plot_timeline(result, args.timeline)
    if args.annotate:
        from gcnsim.isa import liveness
        from gcnsim.timing import render_annotation
        text = render_annotation(program, result, liveness(program))
        print(text, file=sys.stderr if args.json else sys.stdout, end="")


def _without_wall_clock(doc: dict) -> dict:
    """JSON output is byte-identical run to run: the emulator's wall time stays in the text view only."""
    doc = {k: v for k, v in doc.items() if k != "emulation_seconds"}
    if "passes" in doc:
        doc["passes"] = [{k: v for k, v in p.items() if k != "emulation_seconds"} for p in doc["passes"]]
    return doc


def _progress_bar(name: str):
    from .progress import counter
    return counter(f"emulating {name} (workgroup batches)")

def _render(doc: dict) -> str:
    if "passes" in doc:
        lines = [f"{doc['effect']} ({doc['variant']}, {doc['size']}) on {doc['target']}:"]
        for entry in doc["passes"]:
            lines.append(f"  {entry['pass']}: " + _summary(entry))
            lines += [f"      {b['summary']}" for b in entry["buffers"] if not b["ok"]]
        if "total_ms" in doc:
            lines.append(f"  total {doc['total_ms']:.4f} ms including the cost between dispatches "
                         f"(passes alone {doc['pass_sum_ms']:.4f} ms)")
        return "\n".join(lines)
    lines = [f"{doc['kernel']} ({doc['source']}) on {doc['target']}: " + _summary(doc, doc["reference"])]
    lines += [f"  {b['summary']}" for b in doc["buffers"]]
    return "\n".join(lines)


def _summary(entry: dict, reference: str = "PoCL") -> str:
    text = (f"{entry['generation']} ({entry['mcpu']}), {entry['waves']} waves, {entry['wave_instructions']} "
            f"wave-instructions emulated in {entry['emulation_seconds']:.2f} s")
    if entry.get("valu_lane_utilisation") is not None:
        text += f", VALU lanes busy {100 * entry['valu_lane_utilisation']:.0f}%"
    text += f"; check vs {reference}: {entry['check']}"
    if "time_ms" in entry:
        text += (f"\n      predicted {entry['time_ms']:.4f} ms ({entry['cycles']} cycles at {entry['clock_mhz']:g} MHz), "
                 f"{entry['waves_per_simd']} waves/SIMD static, {entry['achieved_waves_per_simd']:.2f} achieved; "
                 + _stall_text(entry))
    return text


def _stall_text(entry: dict) -> str:
    total = sum(entry["stalls"].values()) or 1
    top = sorted(entry["stalls"].items(), key=lambda kv: -kv[1])[:4]
    return "wave-slot cycles: " + ", ".join(f"{name} {100 * cycles / total:.0f}%" for name, cycles in top)
