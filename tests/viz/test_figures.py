"""Figures without pyplot: saved as PNG files, and shown once in a notebook."""

from docvo.viz.figures import new_figure, save_figure


def test_figure_saved_as_png(tmp_path):
    """save_figure writes a PNG without pyplot."""
    fig = new_figure(figsize=(2, 2))
    fig.subplots().plot([0, 1], [1, 0])
    save_figure(fig, tmp_path / "f.png")
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_show_figure_displays_one_png_and_closes_the_pyplot_figure(monkeypatch):
    """show_figure (the notebooks' display helper) hands IPython one PNG and closes the figure in
    pyplot, so a notebook does not show it a second time."""
    import matplotlib

    matplotlib.use("Agg")
    import IPython.display
    import matplotlib.pyplot as plt

    from docvo.viz.figures import show_figure

    shown = []
    monkeypatch.setattr(IPython.display, "display", lambda obj: shown.append(obj))
    fig = plt.figure()
    fig.subplots().plot([0, 1], [1, 0])
    show_figure(fig)
    assert len(shown) == 1 and shown[0].data[:8] == b"\x89PNG\r\n\x1a\n"
    assert not plt.fignum_exists(fig.number)
