"""Scenes: declared studies, their TOML files, and the thesis's figures (and the scenes beyond
the thesis) as built-ins.

>>> from kinsieve import scenes
>>> scene = scenes.builtin("fig4_06")
>>> [phi0 for _, phi0 in scene.panels]
[0.3, 0.5, 0.8]
"""

from .builtin import BEYOND_THESIS, BUILTIN, builtin
from .loading import dumps, from_dict, load, loads, reference, template, to_dict
from .model import KINDS, ContinuumTable, GatesTable, QuickTable, Scene, SceneError
from .render import Rendered, render
from .report import write_report

__all__ = [
    "BEYOND_THESIS",
    "BUILTIN",
    "KINDS",
    "ContinuumTable",
    "GatesTable",
    "QuickTable",
    "Rendered",
    "Scene",
    "SceneError",
    "builtin",
    "dumps",
    "from_dict",
    "load",
    "loads",
    "reference",
    "render",
    "template",
    "to_dict",
    "write_report",
]
