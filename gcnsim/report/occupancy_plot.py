"""The occupancy plot: waves per SIMD against VGPRs, SGPRs and LDS (step curves of the hardware rule), with each
kernel marked where it sits. One curve per distinct rule (targets sharing a curve share a label)."""
from __future__ import annotations

from collections import OrderedDict

from ..occupancy import KernelOccupancy, occupancy

PANELS = (
    ("vgprs", "VGPRs per work-item", "by_vgprs"),
    ("sgprs", "SGPRs per wave (incl. VCC/FLAT_SCRATCH/XNACK)", "by_sgprs"),
    ("lds", "LDS bytes per workgroup", "by_lds"),
)
MAX_NAMES = 3        # kernel names per marked point; more are counted
SGPR_AXIS_MAX = 104  # every GCN generation can use this many (GFX8/9: 102 addressable + VCC)


def _curve(target, panel: str, group_size: int) -> tuple[list[int], list[int]]:
    """The resource's own limit (others minimal) at every allocation step of the resource."""
    if panel == "vgprs":
        xs = list(range(1, target.vgpr.max_per_wave + 1))
        ys = [occupancy(target, vgprs=x, sgprs=1, group_size=64).by_vgprs for x in xs]
    elif panel == "sgprs":
        xs = list(range(1, SGPR_AXIS_MAX + 1))   # the same axis for every generation, so equal curves merge
        ys = [occupancy(target, vgprs=1, sgprs=x, group_size=64).by_sgprs for x in xs]
    else:
        step = target.lds.granule_bytes
        xs = list(range(0, target.lds.max_bytes_per_workgroup + 1, step))
        ys = [occupancy(target, vgprs=1, sgprs=1, lds_bytes=x, group_size=group_size).by_lds for x in xs]
    return xs, ys


def _curves(items, panel: str):
    """Distinct curves -> the target names (and group size, for LDS) that have them."""
    curves: OrderedDict = OrderedDict()
    for target, result in items:
        group = result.occupancy.group_size if panel == "lds" else 0
        xs, ys = _curve(target, panel, group)
        key = (tuple(xs), tuple(ys))
        label = target.name + (f" ({group} work-items)" if panel == "lds" else "")
        curves.setdefault(key, [])
        if label not in curves[key]:
            curves[key].append(label)
    return curves


def _mark_kernels(ax, items, panel: str, by_field: str) -> None:
    """One dot per distinct (used, limit) point, labelled with the kernels sitting there."""
    points: OrderedDict = OrderedDict()
    for target, result in items:
        occ = result.occupancy
        used = {"vgprs": occ.vgprs, "sgprs": occ.sgprs, "lds": occ.lds_bytes}[panel]
        names = points.setdefault((used, getattr(occ, by_field)), [])
        label = f"{result.kernel} ({occ.waves_per_simd} waves, {occ.limiter})"
        if label not in names:
            names.append(label)
    for index, ((used, limit), names) in enumerate(points.items()):
        ax.plot([used], [limit], marker="o", markersize=7, color="black", zorder=5)
        text = "\n".join(names[:MAX_NAMES]) + (f"\n+{len(names) - MAX_NAMES} more" if len(names) > MAX_NAMES else "")
        ax.annotate(text, (used, limit), textcoords="offset points", xytext=(8, -12 - 22 * (index % 4)),
                    fontsize=7, va="top", arrowprops={"arrowstyle": "-", "color": "0.5", "linewidth": 0.6})


def plot_occupancy(items: list[tuple[object, KernelOccupancy]], path: str) -> None:
    """Write the plot for (Target, KernelOccupancy) pairs to `path` (PNG)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(16, 5.2))
    for ax, (panel, xlabel, by_field) in zip(axes, PANELS):
        for (xs, ys), labels in _curves(items, panel).items():
            ax.plot(xs, ys, drawstyle="steps-post", linewidth=1.6, label=", ".join(labels))
        _mark_kernels(ax, items, panel, by_field)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("waves per SIMD")
        ax.set_ylim(0, 11.5)
        ax.set_yticks(range(0, 11))
        ax.grid(True, alpha=0.3)
        ax.set_title(f"limit from {panel.upper() if panel == 'lds' else panel.upper()[:-1] + 's'}")
        ax.legend(fontsize=7, loc="center right" if panel == "lds" else "upper right")
    fig.suptitle("Occupancy (hardware rule): waves per SIMD against each resource; dots = the kernels")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
