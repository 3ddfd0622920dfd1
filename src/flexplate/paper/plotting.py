"""Figures drawn off-screen (matplotlib's Agg canvas) and written atomically as PNG."""

from __future__ import annotations

import io
from pathlib import Path

from ..io import write_text


def new_figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    return fig


def save_png(fig, path, dpi: int) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return write_text(path, buf.getvalue())
