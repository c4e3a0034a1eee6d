"""The one figure style and save path of every rotoropt plot.

Each plotting function builds a :class:`matplotlib.figure.Figure` directly (no
``pyplot``, no global state, no window: the Agg canvas renders it) with
:func:`new_figure`, draws its axes in the common style (:func:`grid`,
:func:`style_axes`) and writes it with :func:`save_figure`: atomically (a crash never
leaves half a PNG, and the file is listed in a results folder's manifest), in the
format of the file's extension (``.png`` by default; ``.pdf`` and ``.svg`` work too),
at :data:`DPI`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from matplotlib.figure import Figure

from rotoropt.errors import InputError
from rotoropt.files.atomicfile import atomic_write

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.contour import ContourSet
    from matplotlib.text import Text

__all__ = ["DPI", "FAIL_COLOR", "ImagePath", "check_image_path", "grid", "label_contours",
           "new_figure", "save_figure", "style_axes"]

#: Resolution of raster images (dots per inch).
DPI = 130
#: Colour of points that failed: not optimal, no BEMT root, not in the windmill state.
FAIL_COLOR = "tab:red"
#: What a plotting function accepts as the image file.
ImagePath = str | os.PathLike[str]


def check_image_path(path: ImagePath) -> str:
    """The image format of ``path`` (from its extension, default png), or an InputError.

    Call it before a long computation so that a typo in the file name fails first.
    """
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".") or "png"
    supported = Figure().canvas.get_supported_filetypes()
    if fmt not in supported:
        raise InputError(f"cannot write a figure of type '.{fmt}' (use one of "
                         f"{', '.join('.' + k for k in sorted(supported))})",
                         source=os.fspath(path), field="plot", value=path.suffix)
    if path.exists() and path.is_dir():
        raise InputError("is a folder; give a file name for the figure", source=os.fspath(path),
                         field="plot")
    return fmt


def save_figure(fig: Figure, path: ImagePath) -> Path:
    """Write ``fig`` to ``path`` atomically; the format comes from the extension."""
    fmt = check_image_path(path)
    return atomic_write(Path(path), lambda tmp: fig.savefig(tmp, format=fmt, dpi=DPI))


def new_figure(width: float, height: float, *, title: str | None = None) -> Figure:
    """A figure of ``width`` × ``height`` inches, laid out by matplotlib's constrained layout.

    ``title`` becomes the figure's suptitle at medium size.
    """
    fig = Figure(figsize=(width, height), layout="constrained")
    if title is not None:
        fig.suptitle(title, fontsize="medium")
    return fig


def grid(ax: Axes) -> None:
    """The light grid behind the curves that every panel has."""
    ax.grid(True, color="0.88", linewidth=0.7)
    ax.set_axisbelow(True)


def style_axes(ax: Axes, xlabel: str | None = None, ylabel: str | None = None,
               title: str | None = None) -> None:
    """Axis labels, a medium-size panel title and the grid."""
    if xlabel:
        ax.set_xlabel(xlabel)
    if ylabel:
        ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize="medium")
    grid(ax)


def label_contours(ax: Axes, lines: ContourSet, fmt: str = "%g") -> list[Text]:
    """Contour labels that read on any colour: black text on a translucent white box."""
    texts = ax.clabel(lines, fmt=fmt, fontsize="x-small", inline=True, inline_spacing=6)
    for t in texts:
        t.set_color("k")
        t.set_bbox(dict(boxstyle="round,pad=0.12", fc="white", ec="none", alpha=0.75))
    return texts
