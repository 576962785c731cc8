"""Robustness, plot: the paper's Figs 2-4 as PNGs, drawn from the analysis dict."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ctgen.common import text
from ctgen.robustness import gerschgorin

#: Pixels per unit of the complex-plane grid on which the rigorous region is contoured.
REGION_GRID = 600


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def radius_figure(sweep: dict, threshold: float, rigorous: float, title: str, xlabel: str, path: Path) -> Path:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    radius = np.array(sweep["radius"])
    for i in range(radius.shape[1]):
        ax.plot(sweep["angle_deg"], radius[:, i], label=f"r{i + 1}")
    ax.axhline(threshold, color="k", linestyle="--", linewidth=0.8, label=f"|sigma| = {threshold:g} (disk test)")
    ax.axhline(rigorous, color="r", linestyle=":", linewidth=0.8, label=f"stability radius {rigorous:.3g}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("inclusion radius (1/s)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120, format="png")
    plt.close(fig)
    return path


def region_figure(result: dict, path: Path) -> Path:
    """Disks of eq (41), the rigorous region of eq (30) and the exact eigenvalues (Fig. 3)."""
    plt = _pyplot()
    point = result["compensation_error"]["point"]
    kp, kv = np.array(result["gains"]["kp"]), np.array(result["gains"]["kv"])
    blocks = gerschgorin.nominal_blocks(kp, kv)
    radius = np.array(point["radius"])
    sigma = gerschgorin.nominal_eigenvalues(kp, kv)
    eig = np.array([complex(*z) for z in point["eigenvalues"]])
    extent = float(np.max(np.abs(sigma)) + 2.5 * radius.max() + 1)
    re = np.linspace(-extent, extent * 0.4, REGION_GRID)
    im = np.linspace(-extent * 0.7, extent * 0.7, REGION_GRID)
    lam = re[None, :] + 1j * im[:, None]
    margin = np.min(gerschgorin.block_distance(blocks, lam) - radius[:, None, None], axis=0)
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    ax.contourf(re, im, margin, levels=[-1e9, 0], colors=["#ffd8a8"], alpha=0.8)
    ax.contour(re, im, margin, levels=[0], colors=["#d9480f"], linewidths=1)
    t = np.linspace(0, 2 * np.pi, 200)
    for i, r in enumerate(radius):
        for s in np.unique(np.round(sigma[i], 12)):
            ax.plot(s.real + r * np.cos(t), s.imag + r * np.sin(t), "b-", linewidth=0.8,
                    label="disks of eq (41)" if i == 0 else None)
    ax.plot(eig.real, eig.imag, "k.", markersize=2, label="exact eigenvalues of F over the box")
    ax.axvline(0, color="k", linewidth=0.6)
    ax.plot([], [], color="#d9480f", label="rigorous region, eq (30)")
    ax.set_aspect("equal")
    ax.set_xlabel("Re (1/s)")
    ax.set_ylabel("Im (1/s)")
    q = np.round(np.degrees(point["q"]), 2).tolist()
    ax.set_title(f"{result['robot']}: n_C = 0, |dq_i| <= {result['compensation_error']['velocity_bound']:g} rad/s, "
                 f"q = {q} deg", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120, format="png")
    plt.close(fig)
    return path


#: The figures of :func:`figures`, by file name, in the paper's order.
FIGURE_NAMES = ("fig2_radius_link_horizontal.png", "fig3_inclusion_region.png", "fig4_radius_link_vertical.png")


def figures(result: dict, paths: list) -> list[Path]:
    """Write the three figures (FIGURE_NAMES, in that order) at ``paths``, directly (the
    caller stages them, see ctgen.common.files); return the paths."""
    horizontal, region, vertical = (Path(p) for p in paths)
    sweeps = result["compensation_error"]["sweeps"]
    j, k = result["pair"]
    threshold, rigorous = result["disk_threshold"][0], result["stability_radius"][0]
    robot = result["robot"]
    return [
        radius_figure(sweeps["last_link_horizontal"], threshold, rigorous,
                      f"{robot}: radius, n_C = 0, link {k} horizontal (q{j} + q{k} = 0) (paper Fig. 2)",
                      f"q{j} (deg)", horizontal),
        region_figure(result, region),
        radius_figure(sweeps["second_link_vertical"], threshold, rigorous,
                      f"{robot}: radius, n_C = 0, link {j} vertical (q{j} = 90 deg) (paper Fig. 4)",
                      f"q{j} + q{k} (deg)", vertical),
    ]


# -- the region analysis (ctgen.robustness.region) -----------------------------------------------

#: Colours of the three methods (ctgen.robustness.region.METHODS order).
METHOD_STYLES = {"exact": "k-", "radius": "b--", "rigorous": "r:"}


def _file_part(name: str) -> str:
    """A quantity's name as part of a file name (letters, digits, '_' and '.', the rest '_')."""
    return "".join(c if c.isalnum() or c in "_." else "_" for c in name)


def region_figure_names(result: dict) -> list[str]:
    """Two figures per uncertain quantity: the margins against it, and a workspace slice."""
    return [f"{kind}_{_file_part(name)}.png" for name in result["uncertain"] for kind in ("margin", "slice")]


#: The zoomed panel shows this fraction of the distance from the nominal value to the exact
#: end, on either side of the end.
ZOOM_FRACTION = 0.3


def exact_crossing(entry: dict) -> float | None:
    """Where the exact interval of one uncertain quantity ends short of its range (the side
    away from the nominal value that did not hold to the range's end), or None."""
    (low, high), (low_end, high_end) = entry["exact"]["interval"], entry["exact"]["holds_to_range_end"]
    ends = [v for v, held in ((high, high_end), (low, low_end)) if not held]
    return float(ends[0]) if ends else None


def zoom_on(panel, values: np.ndarray, margins: dict, crossing: float | None) -> None:
    """Limit ``panel`` to ZOOM_FRACTION of the way to ``crossing`` on either side of it, its y
    axis to the exact margin inside that window (the full range's axis runs to hundreds and
    hides the crossing, the one number a user wants)."""
    if crossing is None:
        return
    width = ZOOM_FRACTION * max(abs(crossing - values[0]), abs(values[-1] - crossing) / 10, 1e-12)
    inside = (values >= crossing - width) & (values <= crossing + width)
    if inside.sum() < 2:
        return
    shown = np.asarray(margins["exact"], float)[inside]  # the exact test's: the others pass far above
    shown = shown[np.isfinite(shown)]
    if shown.size:
        pad = 0.1 * max(shown.max() - shown.min(), 1e-12)
        panel.set_ylim(min(shown.min(), 0) - pad, max(shown.max(), 0) + pad)
    panel.set_xlim(crossing - width, crossing + width)


def region_figures(result: dict, paths: list) -> list[Path]:
    """Write :func:`region_figure_names`'s figures at ``paths`` (staged by the caller)."""
    plt = _pyplot()
    out, paths = [], iter(Path(p) for p in paths)
    for name, data in result["figures"].items():
        unit = result["uncertain"][name]["unit"]
        shown = text.shown(name)
        fig, (ax, zoom) = plt.subplots(1, 2, figsize=(11.0, 4.2))
        values = np.asarray(data["values"], float)
        crossing = exact_crossing(result["uncertain"][name])
        for panel in (ax, zoom):
            for method, style in METHOD_STYLES.items():
                panel.plot(values, data["margins"][method], style, label=method)
            panel.axhline(0, color="grey", linewidth=0.8)
            panel.set_xlabel(f"{shown} ({unit})" if unit else shown)
            panel.grid(alpha=0.3)
            if crossing is not None:
                panel.axvline(crossing, color="#d9480f", linestyle=":", linewidth=1.2,
                              label=f"exact end {crossing:.4g}{' ' + unit if unit else ''}")
        ax.set_ylabel("margin (1/s): < 0 passes")
        ax.set_title(f"{result['robot']}: margins at the exact worst operating point, the whole range", fontsize=9)
        zoom_on(zoom, values, data["margins"], crossing)
        zoom.set_title("about the exact end, where the loop stops passing" if crossing is not None
                       else "the exact test holds to the range's end", fontsize=9)
        zoom.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
        fig.tight_layout()
        path = next(paths)
        fig.savefig(path, dpi=120, format="png")
        plt.close(fig)
        out.append(path)
        cut = data["slice"]
        j, k = cut["joints"]
        fig, ax = plt.subplots(figsize=(6.4, 5.0))
        margin = np.array(cut["exact_margin"])
        image = ax.contourf(cut["q_k"], cut["q_j"], margin, levels=20, cmap="viridis")
        ax.contour(cut["q_k"], cut["q_j"], margin, levels=[0], colors=["r"], linewidths=1.2)
        fig.colorbar(image, ax=ax, label="max Re(eig F) (1/s)")
        ax.set_xlabel(f"q{k} (rad)")
        ax.set_ylabel(f"q{j} (rad)")
        ax.set_title(f"{result['robot']}: exact margin, {shown} = {cut['value']:.4g}{' ' + unit if unit else ''} "
                     "(past the exact end), other coordinates at the worst point;\ninside the red zero contour "
                     "the loop fails", fontsize=9)
        fig.tight_layout()
        path = next(paths)
        fig.savefig(path, dpi=120, format="png")
        plt.close(fig)
        out.append(path)
    return out


# -- along a reference trajectory (ctgen.robustness.certificate) --------------------------------


def trajectory_figure_names(result: dict) -> list[str]:
    """One figure per uncertain quantity: the exact margin along the reference."""
    return [f"trajectory_{_file_part(name)}.png" for name in result["uncertain"]]


def trajectory_figures(result: dict, paths: list) -> list[Path]:
    """Write :func:`trajectory_figure_names`'s figures at ``paths`` (staged by the caller): the
    exact margin against t at the searched and certified ends, the samples marked."""
    plt = _pyplot()
    out = []
    for (name, data), path in zip(result["figures"].items(), paths):
        unit = result["uncertain"][name]["unit"]
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for label, margin in data["margins"].items():
            ax.plot(data["t"], margin, "r-" if label.startswith("searched") else "b-", linewidth=1.0,
                    label=f"{text.shown(name)} = {label.split()[1]}{' ' + unit if unit else ''} ({label.split()[0]})")
        for t in data["sample_t"]:
            ax.axvline(t, color="grey", linewidth=0.3, alpha=0.5)
        ax.axhline(0, color="k", linewidth=0.8)
        ax.set_xlabel("t (s): samples grey")
        ax.set_ylabel("max Re(eig F) (1/s)")
        ax.set_title(f"{result['robot']}: frozen-time margin along the reference", fontsize=9)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(Path(path), dpi=120, format="png")
        plt.close(fig)
        out.append(Path(path))
    return out
