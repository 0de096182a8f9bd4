"""Evergreen emulator speed at full size: fog's fused density/lighting pass (160 x 90 x 64 froxels, 14400
wavefronts) and SSR's raymarch on hd5870, emulated only (the PoCL check is `gcnsim simulate ... --check`)."""
from __future__ import annotations

import time

from effects.runner import build_settings, pass_launch, source_path
from gcnsim.compile import compile_source
from gcnsim.emu_vliw import emulate

PASSES = ("fog:density_lighting", "ssr:raymarch")


def main() -> dict:
    out = {}
    for ref in PASSES:
        spec, launch = pass_launch(ref, "default", "full")
        (kernel,) = compile_source(source_path(spec), "hd5870", kernel=spec.kernel, **build_settings(spec))
        start = time.perf_counter()
        run = emulate(kernel, launch)
        seconds = time.perf_counter() - start
        totals = run.streams.totals()
        out[ref] = {"seconds": round(seconds, 2), "wavefronts": totals["waves"], "bundles": totals["bundles"],
                    "wavefront_bundles_per_second": round(totals["bundles"] / seconds)}
    return out


if __name__ == "__main__":
    print(main())
