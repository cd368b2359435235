"""Sphinx configuration of the kinsieve documentation.

Pages are MyST Markdown (myst-parser), the API reference is autodoc with numpydoc docstrings,
the command line is generated from its argparse parsers (sphinx-argparse) and the gallery is
executed at build time (sphinx-gallery). Three build steps write the pages that come from
the package itself (never committed; their images and raw outputs go into ``_generated/``):
``reference/scene-keys.md`` from the scene registry, ``figures.md`` with the thesis's figures
rendered by the built-in scenes, and ``benchmarks.md`` from ``kinsieve bench``. Every PNG
figure of the built site is checked to be lossless full colour.
"""

from __future__ import annotations

import os
import re
import time
from pathlib import Path
from typing import Any

import kinsieve

project = "kinsieve"
author = "kinsieve developers"
copyright = "2026, kinsieve developers"
release = kinsieve.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "sphinxarg.ext",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the numpydoc sections give the types
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
exclude_patterns = ["_build", "_generated", "sg_execution_times.rst"]
html_theme = "alabaster"
html_static_path: list[str] = []

HERE = Path(__file__).resolve().parent
GENERATED = HERE / "_generated"

sphinx_gallery_conf = {
    "examples_dirs": str(HERE.parent / "examples" / "gallery"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r".*\.py$",  # every example runs, not only plot_*.py
    "download_all_examples": False,
    "write_computation_times": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "compress_images": (),  # no optipng: images stay as matplotlib writes them
    "image_scrapers": ("matplotlib",),
}


def _write_if_changed(path: Path, text: str) -> None:
    """Write ``path`` only when its text changes, so that Sphinx rebuilds only what did."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def scene_keys_page() -> str:
    """The scene key reference: every kind's keys and tables, from the scene registry."""
    from kinsieve import scenes

    intro = (
        "# Scene keys\n\n"
        "Generated at build time from the registry of scene kinds "
        "(`kinsieve.scenes.model.KIND_SCHEMAS`, paired with their renderers in "
        "`kinsieve.scenes.render.REGISTRY`) and the key fields of `kinsieve.scenes.model`: the "
        "same source the loader, `kinsieve scene template KIND` and `kinsieve scene reference` "
        "read, so this page lists exactly the keys the loader accepts. How to write a scene "
        "file: {doc}`/how-to/scene-files`.\n\n## Every kind and table\n\n"
    )
    return intro + scenes.reference()


def _render_thesis_figures() -> str:
    """Every built-in scene at its quick sizes, rendered into ``_generated/figures``; returns
    their ``report.md`` without its title, its figures linked from the page's folder."""
    from kinsieve import scenes

    out = GENERATED / "figures"
    began = time.perf_counter()
    results = [
        scenes.render(scene, out, quick=True, seed=1, progress=False)
        for scene in scenes.BUILTIN.values()
    ]
    elapsed = time.perf_counter() - began
    path = scenes.write_report(results, out / "report.md", quick=True, seed=1, elapsed=elapsed)
    body = Path(path).read_text(encoding="utf-8").split("\n", 1)[1]
    return re.sub(r"\]\((\w+\.png)\)", r"](_generated/figures/\1)", body)


def thesis_figures_page() -> str:
    """The page of the thesis's figures: the ``report.md`` of the built-in scenes, rendered at
    build time, with each figure, its numbers and what the thesis says about it."""
    intro = (
        "# Thesis figures\n\n"
        "Chapter 4 of the thesis redone by the built-in scenes, and the two scenes beyond it, "
        "rendered while these pages were built at `kinsieve figures --quick` sizes (smaller "
        "ensembles: the same physics, more noise); below is the `report.md` of that run. "
        "`kinsieve figures --out DIR` makes them at full size with their numbers (`.npz`, a "
        "JSON sidecar) and `report.md`; `kinsieve figures --only fig4_16 --out DIR` makes one. "
        "Figs. 4.13 and 4.15 of the thesis are schematics of the fluxes at a node, not "
        "results, so they are not regenerated.\n"
    )
    return intro + _render_thesis_figures()


def benchmarks_page() -> str:
    """The benchmarks page: ``kinsieve bench --quick`` run at build time, its ``bench.md``
    shown as written (nothing typed by hand) with its figure."""
    from kinsieve.bench import write_bench

    out = GENERATED / "bench"
    write_bench(out, quick=True, seed=1)
    report = (out / "bench.md").read_text(encoding="utf-8")
    body = report.split("\n", 1)[1]  # the page has its own title
    return (
        "# Benchmarks\n\n"
        "This page is `kinsieve bench --quick --out DIR` run while the documentation was built, "
        "on the machine that built it: the tables below are its `bench.md`, unedited, and the "
        "figure its `pareto.png` (`speed_vs_error.csv` holds the same rows). Without `--quick` "
        "the command measures larger grids and ensembles. Recorded measurements of the kernels, "
        "whole runs, pools and checkpoints, each with the command that prints it, are in "
        "{doc}`/explanation/performance`.\n\n"
        "![Speed against error](_generated/bench/pareto.png)\n\n" + body
    )


def _write_generated_pages(_app: object) -> None:
    _write_if_changed(HERE / "reference" / "scene-keys.md", scene_keys_page())
    _write_if_changed(HERE / "figures.md", thesis_figures_page())
    _write_if_changed(HERE / "benchmarks.md", benchmarks_page())


def _check_lossless_pngs(app: Any, exception: Exception | None) -> None:
    """Refuse a palette-quantised or greyscale PNG among the figures of the built pages (the
    theme's own icons are not figures): every figure is lossless full colour, so a difference
    map shows its values, not false bands."""
    if exception is not None or app.builder.format != "html":
        return
    from PIL import Image

    bad = []
    for png in (Path(app.outdir) / "_images").rglob("*.png"):  # every figure of a page
        with Image.open(png) as image:
            if image.mode not in ("RGB", "RGBA"):
                bad.append(f"{png.relative_to(app.outdir)} ({image.mode})")
    if bad:
        raise RuntimeError(f"PNGs not in full colour: {', '.join(bad)}")


def setup(app: Any) -> None:
    os.environ.setdefault("MPLBACKEND", "Agg")
    app.connect("builder-inited", _write_generated_pages)
    app.connect("build-finished", _check_lossless_pngs)
