"""Checks of a drawn matplotlib figure shared by the figure tests: no legend covers a panel."""

from __future__ import annotations

from typing import Any


def legend_overlaps(fig: Any) -> list[str]:
    """Every (legend, panel) pair whose boxes overlap, after drawing ``fig``: a legend
    inside (or partly over) a panel may cover its curves; one outside every panel cannot."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    panels = [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]
    out = []
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in panels:
            if box.overlaps(ax.get_window_extent(renderer)):
                out.append(f"legend {[t.get_text() for t in legend.get_texts()][:2]} over panel {ax.get_title()!r}")
    return out


class Captured:
    """A ``save_figure`` stand-in that keeps the figure (open) instead of writing it."""

    def __init__(self) -> None:
        self.figures: list[Any] = []

    def __call__(self, fig: Any, path: Any) -> Any:
        self.figures.append(fig)
        return path
