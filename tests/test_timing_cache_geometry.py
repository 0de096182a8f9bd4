"""Set-associative caches (gcnsim.timing.cache_geometry and the compiled core's line caches) with the target files'
geometry: each set of a cache is one LRU cache id of linecache."""
from __future__ import annotations

from hypothesis import given, settings, strategies as st

from gcnsim.targets import load_target
from gcnsim.timing import linecache
from gcnsim.timing.cache_geometry import CacheGeometry


def test_target_geometries_have_sources():
    ps4 = load_target("ps4")
    l1 = CacheGeometry(ps4.l1.size_bytes, ps4.l1.line_bytes, ps4.l1.ways)
    assert (l1.lines, l1.effective_ways, l1.sets) == (256, 64, 4)          # vgleaks: 64-way, 256 lines
    slice_bytes = ps4.l2.size_bytes // ps4.l2.slices
    l2 = CacheGeometry(slice_bytes, ps4.l1.line_bytes, ps4.l2.ways)
    assert (l2.effective_ways, l2.sets) == (8, 128)                          # 64 KiB slices, 8-way (vgleaks)
    for path in ("l1.ways", "l2.ways", "scalar_cache.ways"):
        assert ps4.source(path)
    assert "scalar_cache.ways" in ps4.guesses()
    assert CacheGeometry(4096, 64, None).sets == 1 and CacheGeometry(4096, 64, 0).effective_ways == 64


class _Reference:
    """Set-associative true LRU in plain Python (the rule the compiled caches must follow)."""

    def __init__(self, sets, ways):
        self.sets, self.ways = [dict() for _ in range(sets)], ways

    def access(self, line, write):
        lines = self.sets[line % len(self.sets)]
        if line in lines:
            lines[line] = lines.pop(line) or write
            return True, None
        victim = None
        if len(lines) >= self.ways:
            old = next(iter(lines))
            if lines.pop(old):
                victim = old
        lines[line] = write
        return False, victim


def _compiled(sets, ways):
    caches = linecache.new_caches([ways] * sets)

    def access(line, write):
        hit, _, evicted, victim, _ = linecache.access(caches, line % sets, line, write)
        return bool(hit), (int(victim) if evicted else None)
    return access


@settings(max_examples=40, deadline=None)
@given(st.integers(min_value=1, max_value=4), st.integers(min_value=1, max_value=6),
       st.lists(st.tuples(st.integers(min_value=0, max_value=60), st.booleans()), min_size=1, max_size=200))
def test_compiled_sets_follow_the_reference_lru(sets, ways, accesses):
    ref, compiled = _Reference(sets, ways), _compiled(sets, ways)
    assert [compiled(line, w) for line, w in accesses] == [ref.access(line, w) for line, w in accesses]


def test_just_over_capacity_reuse_is_not_all_misses():
    """A fully associative LRU gives 0 hits for a cyclic reuse distance just over capacity; sets spread it."""
    pattern = list(range(256)) + [256, 260, 264, 268]    # 260 lines: set 0 over its 64 ways, sets 1-3 not
    full, assoc = _Reference(1, 256), _Reference(4, 64)
    full_hits = assoc_hits = 0
    for _ in range(4):
        for line in pattern:
            full_hits += full.access(line, False)[0]
            assoc_hits += assoc.access(line, False)[0]
    assert full_hits == 0 and assoc_hits > 0
