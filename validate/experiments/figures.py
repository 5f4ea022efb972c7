"""Figures shared by the experiments, each returned as PNG bytes (matplotlib Agg, no global state).

``image_grid``: rows of images side by side, the row's label in its first title. A panel is either radiance
(H, W, 3), tone-mapped (``scenes.preview.tone_mapped``) at its row's exposure — the ``auto_exposure`` of the row's first
radiance panel, so a row compares like with like —, an 8-bit RGB picture (H, W, 3) uint8, drawn as it is, or a
signed relative error (H, W), drawn on a diverging map clipped at ±``error_limit`` (red: brighter than the row's
first image), grey where undefined.
"""

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import Normalize
from matplotlib.figure import Figure as MplFigure

from skyref.scenes.preview import auto_exposure, tone_mapped
from skyref.validate.experiments.result import figure_png

Panel = tuple[str, np.ndarray]


def image_grid(rows: list[tuple[str, list[Panel]]], error_limit: float = 0.1) -> bytes:
    """The grid of ``rows`` (label, panels) as PNG bytes (module docstring).

    Parameters
    ----------
    rows : list of (str, list of Panel)
        Per row its label and panels: (title, radiance (H, W, 3), an 8-bit picture (H, W, 3) uint8 or signed
        relative error (H, W)).
    error_limit : float
        The error maps' colour range ±, dimensionless.

    Returns
    -------
    bytes
        PNG.
    """
    columns = max(len(panels) for _, panels in rows)
    first = rows[0][1][0][1]
    aspect = first.shape[0] / first.shape[1]
    figure = MplFigure(figsize=(3.2 * columns + 0.8, (3.2 * aspect + 0.5) * len(rows) + 0.3))
    axes = figure.subplots(len(rows), columns, squeeze=False)
    cmap = colormaps["RdBu_r"].with_extremes(bad=(0.63, 0.63, 0.63))
    norm = Normalize(-error_limit, error_limit)
    mappable = None
    for r, (label, panels) in enumerate(rows):
        radiance = [image for _, image in panels if image.ndim == 3 and image.dtype != np.uint8]
        exposure = auto_exposure(np.nan_to_num(radiance[0])) if radiance else 1.0
        for c in range(columns):
            axis = axes[r][c]
            axis.set_xticks([])
            axis.set_yticks([])
            if c >= len(panels):
                axis.set_axis_off()
                continue
            title, image = panels[c]
            if image.dtype == np.uint8:
                axis.imshow(image, interpolation="nearest")
            elif image.ndim == 3:
                axis.imshow(tone_mapped(np.nan_to_num(image), exposure), interpolation="nearest")
            else:
                mappable = axis.imshow(np.ma.masked_invalid(image), cmap=cmap, norm=norm, interpolation="nearest")
            axis.set_title(f"{label}: {title}" if c == 0 else title, fontsize=8)
    if mappable is not None:
        bar = figure.colorbar(mappable, ax=axes, shrink=0.6, pad=0.02)
        bar.set_label("relative error of Y", fontsize=8)
    return figure_png(figure)
