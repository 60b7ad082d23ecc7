"""Figure output shared by the picture commands: PNGs are written atomically."""

import os
from pathlib import Path


def save_figure(fig, out, dpi: int = 80) -> Path:
    """Save ``fig`` to ``out`` through a temporary file and close it; never leaves a partial PNG."""
    import matplotlib.pyplot as plt

    out = Path(out)
    tmp = out.parent / (".%s.partial-%d.png" % (out.stem, os.getpid()))
    try:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
        os.replace(tmp, out)
    finally:
        plt.close(fig)
        if tmp.exists():
            tmp.unlink()
    return out
