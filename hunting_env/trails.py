"""Compatibility re-export: moved (2.0) to :mod:`hunting_env.render.trails`; names imported from
here keep working, new code should import from there."""

from .render.trails import TRAIL_LENGTH, WorldCamera

__all__ = ["TRAIL_LENGTH", "WorldCamera"]
