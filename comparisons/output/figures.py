"""Figure files: the formats matplotlib writes, and saving a figure (Agg backend, tight
bounding box, the figure closed after writing).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402



#: File extensions a figure can be written as (matplotlib's Agg formats).
FIGURE_FORMATS = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp")


def save_figure(fig: "plt.Figure", path: str | Path) -> Path:
    """Write the figure atomically (rendered in memory, then the project's atomic write:
    a full disk or an interrupt never leaves a truncated figure under the final name)."""
    import io

    from comparisons.runtime.checkpoints import atomic_write_bytes

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buffer = io.BytesIO()
    try:
        fig.savefig(buffer, format=path.suffix.lstrip(".").lower() or "png", dpi=120)
    finally:
        plt.close(fig)
    atomic_write_bytes(path, buffer.getvalue())
    return path
