"""``render_mode="human"``: frames shown in a pygame window.

The only module of :mod:`hunting_env.render` that touches pygame (the ``[render]`` extra), and
only when a frame is shown: building frames needs NumPy alone. A missing display or pygame
raises ``RuntimeError`` naming the way out (``rgb_array`` and ``save_video``) instead of SDL's
silent fallback to an invisible window.
"""

from __future__ import annotations

import os

import numpy as np

from ..extras import install_command


class Window:
    """A pygame window opened on the first :meth:`show`; :meth:`close` closes it (the next
    ``show`` opens a new one)."""

    def __init__(self) -> None:
        self._surface = None
        self._clock = None

    def show(self, frame: np.ndarray, fps: float | None = None) -> None:
        """Show ``frame`` ((H, W, 3) uint8) in the window, at most ``fps`` frames/s.

        Needs a display (``DISPLAY`` or ``WAYLAND_DISPLAY``, or ``SDL_VIDEODRIVER`` set, e.g.
        ``dummy`` for headless tests) and pygame (``pip install pygame-ce``); otherwise raises
        ``RuntimeError``: use ``render_mode="rgb_array"`` and ``save_video`` instead.
        Closing the window (its close button) closes it.
        """
        frame = np.asarray(frame)
        if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
            raise ValueError(f"frame has shape {frame.shape} dtype {frame.dtype}: allowed "
                             "(H, W, 3) uint8")
        pygame = _human_pygame()
        size = (frame.shape[1], frame.shape[0])
        if (self._surface is None or pygame.display.get_surface() is None
                or self._surface.get_size() != size):
            try:
                pygame.display.init()
                pygame.display.set_caption("hunting_env")
                self._surface = pygame.display.set_mode(size)
            except pygame.error as e:
                raise RuntimeError(
                    f"render_mode='human' could not open a window ({e}); check DISPLAY / "
                    "WAYLAND_DISPLAY, or use render_mode='rgb_array'") from e
            driver = pygame.display.get_driver()
            asked = os.environ.get("SDL_VIDEODRIVER", "").lower()
            if driver in ("offscreen", "dummy") and driver not in asked:
                # SDL quietly falls back to an invisible window when the display is unusable.
                pygame.display.quit()
                self._surface = None
                raise RuntimeError(
                    f"render_mode='human' found no usable display (SDL fell back to its "
                    f"'{driver}' driver; DISPLAY={os.environ.get('DISPLAY')!r}); use "
                    "render_mode='rgb_array', or set SDL_VIDEODRIVER=dummy to allow an "
                    "invisible window")
            self._clock = pygame.time.Clock()
        image = pygame.image.frombuffer(np.ascontiguousarray(frame).tobytes(),
                                        (frame.shape[1], frame.shape[0]), "RGB")
        self._surface.blit(image, (0, 0))
        pygame.display.flip()
        if any(event.type == pygame.QUIT for event in pygame.event.get()):
            self.close()
            return
        if fps is not None and self._clock is not None:
            self._clock.tick(fps)

    def close(self) -> None:
        """Close the window, if one is open (safe to call any time, repeatedly)."""
        if self._surface is not None:
            import pygame

            pygame.display.quit()
            self._surface = None
            self._clock = None


def _human_pygame():
    """pygame, ready for a window, or RuntimeError saying what is missing."""
    if not any(os.environ.get(k) for k in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")):
        raise RuntimeError(
            "render_mode='human' needs a display, and none was found (DISPLAY, WAYLAND_DISPLAY "
            "and SDL_VIDEODRIVER are all unset). Use render_mode='rgb_array' and save frames "
            "with hunting_env.render.save_video, or set SDL_VIDEODRIVER=dummy for a headless "
            "window.")
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError:
        raise RuntimeError(
            "render_mode='human' needs pygame-ce (the [render] extra): "
            f"{install_command('render')}; or use render_mode='rgb_array'.") from None
    return pygame
