"""Matplotlib figures as PNG bytes, for the stages' reports (headless: the Agg backend)."""

from __future__ import annotations

import io


def png_bytes(figure, dpi: int = 110, tight: bool = False) -> bytes:
    """``figure`` rendered as PNG, then closed (so reports do not pile up open figures)."""
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight" if tight else None)
    plt.close(figure)
    return buffer.getvalue()
