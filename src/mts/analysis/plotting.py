"""Shared matplotlib pieces: the fruit sphere, the leaf outline, saving PNG and PDF together."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: figures are files, never windows
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mts.core.files import atomic_path  # noqa: E402

FRUIT_RADIUS = 0.04  # drawn size of the fruit sphere, m


def draw_fruit(ax, centre: np.ndarray, radius: float = FRUIT_RADIUS) -> None:
    u, v = np.mgrid[0:2 * np.pi:24j, 0:np.pi:12j]
    ax.plot_surface(centre[0] + radius * np.cos(u) * np.sin(v), centre[1] + radius * np.sin(u) * np.sin(v),
                    centre[2] + radius * np.cos(v), color="red", alpha=0.5, linewidth=0)


def draw_leaf(ax, position: np.ndarray, angle: float, length: float = 0.14, **style) -> None:
    """The leaf's long axis as a segment in its plane (world y-z, turned by `angle` about x)."""
    half = 0.5 * length * np.array([0.0, np.cos(angle), np.sin(angle)])
    ends = np.stack([position - half, position + half])
    ax.plot(ends[:, 0], ends[:, 1], ends[:, 2], **{"color": "green", "alpha": 0.5, "linewidth": 3, **style})


def set_equal_3d(ax, points: np.ndarray) -> None:
    """Equal scale on the three axes, so paths around the leaf are not distorted."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2 + 0.01
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def save_figure(fig, out_dir: Path, stem: str, formats: tuple[str, ...] = ("png", "pdf")) -> list[Path]:
    paths = []
    for fmt in formats:
        path = out_dir / f"{stem}.{fmt}"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=fmt, dpi=130, bbox_inches="tight",
                        metadata={"CreationDate": None} if fmt == "pdf" else None)
        paths.append(path)
    plt.close(fig)
    return paths
