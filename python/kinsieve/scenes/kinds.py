"""The scene kinds' registry, kept importable here.

The code now lives in two layers: each kind's name, keys and rules are its schema in
:mod:`kinsieve.scenes.model` (:data:`~kinsieve.scenes.model.KIND_SCHEMAS`), and the pairing
of each schema with its renderer and report section is :data:`kinsieve.scenes.render.REGISTRY`.
"""

from .model import KINDS, MIN_COMPARISON_HEIGHT
from .render import REGISTRY, SceneKind, scene_kind

__all__ = ["KINDS", "MIN_COMPARISON_HEIGHT", "REGISTRY", "SceneKind", "scene_kind"]
