"""Sphinx configuration: the API reference (numpydoc docstrings) and the thesis figures."""

from __future__ import annotations

from pathlib import Path

import kinsieve
from kinsieve.scenes import BUILTIN

project = "kinsieve"
author = "kinsieve developers"
copyright = "2026, kinsieve developers"
release = kinsieve.__version__
version = release

extensions = ["sphinx.ext.autodoc", "sphinx.ext.mathjax", "numpydoc"]
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the numpydoc sections give the types
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
exclude_patterns = ["_build"]
html_theme = "alabaster"
html_static_path: list[str] = []

HERE = Path(__file__).parent
GALLERY = HERE / "gallery"


def _gallery_page() -> str:
    """The gallery: every built-in thesis scene whose PNG is in ``gallery/``, with its title
    and what the thesis says (both from the scene, so they are stated once)."""
    lines = [
        "Thesis figures",
        "==============",
        "",
        "Chapter 4 of the thesis redone by ``kinsieve figures --out DIR`` (full sizes). Each",
        "figure's numbers, and where they differ from the thesis, are in the ``report.md``",
        "written next to it.",
        "",
    ]
    for name, scene in BUILTIN.items():
        png = GALLERY / f"{name}.png"
        if not png.exists():
            continue
        lines += [
            scene.title,
            "-" * len(scene.title),
            "",
            f".. image:: gallery/{png.name}",
            f"   :alt: {scene.title}",
            "   :width: 100%",
            "",
        ]
        if scene.thesis:
            lines += [f"*The thesis:* {scene.thesis}", ""]
    return "\n".join(lines) + "\n"


def _write_gallery(_app: object) -> None:
    target = HERE / "gallery.rst"
    text = _gallery_page()
    if not target.exists() or target.read_text(encoding="utf-8") != text:
        target.write_text(text, encoding="utf-8")


def setup(app: object) -> None:
    app.connect("builder-inited", _write_gallery)  # type: ignore[attr-defined]
