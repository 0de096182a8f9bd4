"""`gcnsim compare SOURCE --launch L.toml --variants "-D TAPS=5","-D TAPS=9"` or `gcnsim compare a.cl,b.cl --launch
L.toml`: versions of the user's own kernel or shader (define sets and/or files) side by side on each target, with
the same view as the effects' comparison (ms, waves/SIMD and limiter, VGPRs/SGPRs/LDS, top stalls, the winner)."""
from __future__ import annotations

import shlex
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import BadInput


@dataclass(frozen=True)
class KernelVariant:
    label: str                        # as the user wrote it: "-D TAPS=5", "b.cl", "b.cl -D TAPS=5"
    source: Path
    defines: dict


def parse_define_set(text: str, where: str = "--variants") -> dict:
    """"-D TAPS=5 -D FAST" (or "-DTAPS=5", or "TAPS=5") -> {"TAPS": "5", "FAST": None}."""
    tokens, defines = shlex.split(text), {}
    i = 0
    while i < len(tokens):
        token = tokens[i]
        if token == "-D":
            if i + 1 >= len(tokens):
                raise BadInput(f"{where}: '-D' without a NAME[=VALUE] in {text!r}")
            token, i = tokens[i + 1], i + 1
        elif token.startswith("-D"):
            token = token[2:]
        elif token.startswith("-"):
            raise BadInput(f"{where}: {token!r} in {text!r}: a variant is a set of defines (-D NAME=VALUE)")
        name, eq, value = token.partition("=")
        if not name.isidentifier():
            raise BadInput(f"{where}: {name!r} in {text!r} is not a macro name")
        defines[name] = value if eq else None
        i += 1
    return defines


def kernel_variants(sources_text: str, variants_text: str | None) -> list[KernelVariant]:
    sources = [Path(s.strip()) for s in sources_text.split(",") if s.strip()]
    for source in sources:
        if not source.is_file():
            raise BadInput(f"{source}: no such source file")
    sets = [v.strip() for v in variants_text.split(",") if v.strip()] if variants_text else []
    if len(sources) * max(1, len(sets)) < 2:
        raise BadInput("compare needs two versions: --variants \"-D A=1\",\"-D A=2\" (define sets) or two files "
                       "a.cl,b.cl (or both)")
    out = []
    for source in sources:
        for text in sets or [""]:
            label = " ".join(p for p in (source.name if len(sources) > 1 else "", text) if p)
            out.append(KernelVariant(label=label, source=source, defines=parse_define_set(text) if text else {}))
    labels = [v.label for v in out]
    if len(set(labels)) != len(labels):
        raise BadInput(f"--variants: two versions have the same label ({', '.join(labels)})")
    return out


def measure_variants(variants: list[KernelVariant], launch_path: str, targets: list, options, progress=None):
    """One EffectMeasurement-shaped record per (variant, target): the compare view renders them as it renders
    an effect's variants (one pass: the kernel)."""
    from ..api import measure_kernel
    from ..compile import source_language
    from ..launchfile import launch_defines, load_launch
    from ..pipeline.measurement import EffectMeasurement
    launch = load_launch(launch_path)
    base = {**launch_defines(launch_path), **dict(options.defines)}
    out, done = [], 0
    for variant in variants:
        # a GLSL file's one entry point is main() whatever the file is called (b.comp next to a.comp)
        glsl = source_language(variant.source, options.language) == "glsl"
        for target in targets:
            row = measure_kernel(variant.source, launch, target, kernel=options.kernel or ("main" if glsl else None),
                                 variant=variant.label, defines={**base, **variant.defines},
                                 include_dirs=list(options.include_dirs), compiler=options.compiler,
                                 denormals=options.denormals, language=options.language, strict=options.strict,
                                 shifts=options.shifts)
            row = replace(row, pass_name=launch.kernel)      # one row per launch, whatever the file's kernel name
            out.append(EffectMeasurement(effect=row.effect, variant=variant.label, size=f"launch {launch_path}",
                                         target=row.target, passes=(row,), total_ms=row.time_ms,
                                         pass_sum_ms=row.time_ms, sequence=None))
            done += 1
            if progress:
                progress(done, len(variants) * len(targets))
    return out
