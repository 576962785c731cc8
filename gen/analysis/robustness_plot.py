"""Analysis, robustness figures: the paper's Figs 2-4 as PNGs, drawn from the analysis dict."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ctgen.analysis import gerschgorin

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
