"""The one save path of every figure (rotoropt.plots.figure): format from the extension,
refused before anything is drawn, written whole."""

from __future__ import annotations

import pytest
from matplotlib.figure import Figure

from rotoropt.errors import InputError
from rotoropt.plots import design, operating, schedule, study
from rotoropt.plots.figure import DPI, check_image_path, new_figure, save_figure


def test_save_figure_writes_the_format_of_the_extension(tmp_path):
    fig = new_figure(2.0, 1.0, title="t")
    ax = fig.subplots()
    ax.plot([0, 1], [0, 1])
    png = save_figure(fig, tmp_path / "a.png")
    assert png == tmp_path / "a.png" and png.read_bytes().startswith(b"\x89PNG")
    assert save_figure(fig, tmp_path / "a.svg").read_text().lstrip().startswith("<?xml")
    assert save_figure(fig, tmp_path / "a.pdf").read_bytes().startswith(b"%PDF")
    # no extension: png at the common resolution
    from PIL import Image

    with Image.open(save_figure(fig, tmp_path / "b")) as im:
        assert im.format == "PNG" and im.size == (2 * DPI, 1 * DPI)


def test_bad_image_paths_are_refused_with_the_file_named(tmp_path):
    with pytest.raises(InputError, match=r"'\.xyz'") as err:
        save_figure(Figure(), tmp_path / "a.xyz")
    assert "a.xyz" in str(err.value)
    assert not (tmp_path / "a.xyz").exists()
    with pytest.raises(InputError, match="is a folder"):
        check_image_path(tmp_path)


def test_every_plot_module_saves_through_the_one_function():
    # one save path: the plot modules hold no writer of their own
    for mod in (operating, design, schedule, study):
        assert mod.save_figure is save_figure
        assert not hasattr(mod, "_DPI")
