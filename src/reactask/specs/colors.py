"""The colour names a task spec may give objects and fixtures, as RGBA (every renderer's)."""

from __future__ import annotations

from typing import Mapping

RGBA = tuple[float, float, float, float]

COLORS: Mapping[str, RGBA] = {
    "red": (0.85, 0.15, 0.12, 1), "green": (0.2, 0.65, 0.25, 1), "blue": (0.15, 0.35, 0.85, 1),
    "yellow": (0.95, 0.8, 0.1, 1), "orange": (0.95, 0.5, 0.1, 1), "purple": (0.55, 0.25, 0.7, 1),
    "brown": (0.55, 0.38, 0.22, 1), "gray": (0.55, 0.55, 0.58, 1), "grey": (0.55, 0.55, 0.58, 1),
    "white": (0.95, 0.95, 0.95, 1), "black": (0.1, 0.1, 0.1, 1), "cyan": (0.1, 0.75, 0.8, 1),
    "magenta": (0.85, 0.2, 0.7, 1), "pink": (0.95, 0.6, 0.7, 1),
}


def rgba(name: object) -> RGBA:
    """A colour name's RGBA; unknown names are gray."""
    return COLORS.get(str(name).lower(), COLORS["gray"])
