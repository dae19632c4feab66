"""Frame drawing for the kac_gym environments, through pygame-ce (optional extra).

pygame is imported lazily, inside :func:`import_pygame`, so that ``import
kac_gym`` works without it; rendering without it raises
:class:`RenderDependencyNotInstalled`, which names the extra to install.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium.error import DependencyNotInstalled

INSTALL_HINT = 'pip install "kac-gym[render]"'

WHITE = (255, 255, 255)
BLACK = (0, 0, 0)
GREY = (150, 150, 150)
RED = (200, 40, 40)
POLE_BROWN = (202, 152, 101)
AXLE_BLUE = (129, 132, 203)
LINK_CYAN = (0, 204, 204)
JOINT_YELLOW = (204, 204, 0)


class RenderDependencyNotInstalled(DependencyNotInstalled, ImportError):
    """pygame-ce is missing (a Gymnasium ``DependencyNotInstalled`` and an ``ImportError``)."""


def import_pygame():
    """Import and return the ``pygame`` module, or raise with the install hint."""
    try:
        import pygame
        import pygame.gfxdraw  # noqa: F401  (submodule used by the draw functions)
    except ImportError as exc:
        raise RenderDependencyNotInstalled(f"pygame-ce is not installed, run `{INSTALL_HINT}`") from exc
    return pygame


class Viewer:
    """A pygame window (``"human"``) or off-screen surface (``"rgb_array"``) of fixed size."""

    def __init__(self, render_mode: str, width: int, height: int, fps: int, caption: str):
        if render_mode not in ("human", "rgb_array"):
            raise ValueError(f"render_mode must be 'human' or 'rgb_array', got {render_mode!r}")
        self.pygame = import_pygame()
        self.render_mode = render_mode
        self.width, self.height, self.fps = width, height, fps
        self.window = None
        self.clock = None
        if render_mode == "human":
            self.pygame.display.init()
            self.pygame.display.set_caption(caption)
            self.window = self.pygame.display.set_mode((width, height))
            self.clock = self.pygame.time.Clock()

    def show(self, draw: Callable[[Any, Any], None]) -> np.ndarray | None:
        """Draw one frame with ``draw(pygame, surface)``.

        Returns an ``(height, width, 3)`` uint8 array in ``"rgb_array"`` mode,
        ``None`` in ``"human"`` mode (the window is updated at ``fps``).
        """
        pygame = self.pygame
        surface = pygame.Surface((self.width, self.height))
        surface.fill(WHITE)
        draw(pygame, surface)
        if self.render_mode == "human":
            pygame.event.pump()
            self.window.blit(surface, (0, 0))
            pygame.display.flip()
            self.clock.tick(self.fps)
            return None
        # the surface's RGB bytes, row by row: one copy (surfarray's (width, height) array
        # transposed would cost two, the slower part of a recorded video's step)
        rgb = pygame.image.tobytes(surface, "RGB")
        return np.frombuffer(bytearray(rgb), dtype=np.uint8).reshape(self.height, self.width, 3)

    def close(self) -> None:
        """Close the window (only ``"human"`` mode opens one)."""
        if self.window is not None:
            self.pygame.display.quit()
            self.window = None


def _rotated_rectangle(pygame, surface, start, angle, length, width, colour) -> None:
    """Filled, anti-aliased bar of ``length`` x ``width`` pixels from ``start`` in screen direction ``angle``."""
    direction = pygame.math.Vector2(math.cos(angle), math.sin(angle))
    normal = pygame.math.Vector2(-direction.y, direction.x) * (width / 2.0)
    start = pygame.math.Vector2(start)
    end = start + direction * length
    corners = [start + normal, end + normal, end - normal, start - normal]
    corners = [(c.x, c.y) for c in corners]
    pygame.gfxdraw.aapolygon(surface, corners, colour)
    pygame.gfxdraw.filled_polygon(surface, corners, colour)


def _disc(pygame, surface, centre, radius, colour) -> None:
    x, y, r = int(round(centre[0])), int(round(centre[1])), int(round(radius))
    pygame.gfxdraw.aacircle(surface, x, y, r, colour)
    pygame.gfxdraw.filled_circle(surface, x, y, r, colour)


def draw_cartpole(pygame, surface, state, *, x_threshold: float, half_length: float) -> None:
    """Draw the track (with the +-x_threshold failure marks), the cart and the pole.

    ``state = [x, x_dot, theta, theta_dot]``; theta = 0 is upright, positive
    leans the pole towards +x.
    """
    width, height = surface.get_size()
    world_width = 2.0 * x_threshold * 1.25
    scale = width / world_width  # pixels per metre
    track_y = height * 0.7
    cart_w, cart_h = 50.0, 30.0
    x, theta = float(state[0]), float(state[2])

    pygame.draw.line(surface, BLACK, (0, track_y), (width, track_y), 2)
    for side in (-1.0, 1.0):
        mark_x = width / 2.0 + side * x_threshold * scale
        pygame.draw.line(surface, RED, (mark_x, track_y - 40), (mark_x, track_y + 10), 3)

    cart_x = width / 2.0 + x * scale
    cart_top = track_y - cart_h - 5
    cart = pygame.Rect(0, 0, cart_w, cart_h)
    cart.center = (int(round(cart_x)), int(round(cart_top + cart_h / 2.0)))
    pygame.draw.rect(surface, BLACK, cart)
    for wheel in (-0.3, 0.3):
        _disc(pygame, surface, (cart_x + wheel * cart_w, track_y - 5), 5, GREY)

    pivot = (cart_x, cart_top + cart_h / 4.0)
    pole_len = 2.0 * half_length * scale
    # screen angle: straight up is -pi/2, clockwise positive (screen y points down)
    _rotated_rectangle(pygame, surface, pivot, theta - math.pi / 2.0, pole_len, 10.0, POLE_BROWN)
    _disc(pygame, surface, pivot, 5, AXLE_BLUE)


def draw_acrobot(
    pygame, surface, state, *, link_length_1: float, link_length_2: float, goal: str
) -> None:
    """Draw the two links, the joints and the goal marker.

    ``state = [theta1, theta2, dtheta1, dtheta2]``; theta1 = 0 hangs straight
    down, theta2 is relative to link 1. The goal marker is the tip line
    (height 1 above the pivot) for ``goal="tip"``, and the upright position
    of link 1 (dashed) for ``goal="theta1"``.
    """
    width, height = surface.get_size()
    reach = link_length_1 + link_length_2 + 0.2
    scale = min(width, height) / (2.0 * reach)
    cx, cy = width / 2.0, height / 2.0
    t1, t2 = float(state[0]), float(state[1])

    def to_screen(px: float, py: float) -> tuple[float, float]:
        return cx + px * scale, cy - py * scale

    if goal == "tip":
        y_line = to_screen(0.0, 1.0)[1]
        pygame.draw.line(surface, BLACK, (cx - reach * scale, y_line), (cx + reach * scale, y_line), 2)
    else:
        top = to_screen(0.0, link_length_1)[1]
        n_dash = 8
        for i in range(0, n_dash, 2):
            y_a = cy + (top - cy) * i / n_dash
            y_b = cy + (top - cy) * (i + 1) / n_dash
            pygame.draw.line(surface, GREY, (cx, y_a), (cx, y_b), 3)

    p1 = (link_length_1 * math.sin(t1), -link_length_1 * math.cos(t1))
    p2 = (p1[0] + link_length_2 * math.sin(t1 + t2), p1[1] - link_length_2 * math.cos(t1 + t2))
    joints = [to_screen(0.0, 0.0), to_screen(*p1), to_screen(*p2)]
    for start, end in zip(joints[:-1], joints[1:], strict=True):
        angle = math.atan2(end[1] - start[1], end[0] - start[0])
        length = math.hypot(end[0] - start[0], end[1] - start[1])
        _rotated_rectangle(pygame, surface, start, angle, length, 0.2 * scale, LINK_CYAN)
    for joint in joints[:-1]:
        _disc(pygame, surface, joint, 0.1 * scale, JOINT_YELLOW)
