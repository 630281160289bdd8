"""Rendering of the point-mass reach (:class:`envs.point_reach.PointReachEnv`): numpy only.

:func:`frame` draws the env's current state into a ``(height, width, 3)`` uint8 frame with a
small rasteriser (discs, rings and polylines); :func:`show` puts a frame in a matplotlib window
(``render_mode="human"``; matplotlib is imported only then) and :func:`close` closes it. The
env keeps the episode's :class:`Canvas` in ``env._canvas`` and the window in ``env._window``.
"""

from __future__ import annotations

import math
import os
import sys
from functools import lru_cache, partial

import numpy as np


def frame(env) -> np.ndarray:
    """The frame of ``env`` now (white before the first reset); caches the canvas on ``env``."""
    trajectory = getattr(env, "_trajectory", None)
    if trajectory is None:  # before the first reset: an empty view
        return np.full((env._height, env._width, 3), 255, dtype=np.uint8)
    canvas = env._canvas
    if canvas is None or canvas.trajectory is not trajectory:
        canvas = env._canvas = Canvas(env, trajectory)
    return canvas.frame(env)


def show(env, image: np.ndarray) -> None:
    """Show ``image`` in the env's matplotlib window, opening it at the first call."""
    if env._window is None:
        env._window = open_window(image, env.metadata["render_fps"])
    figure, artist, pause = env._window
    artist.set_data(image)
    figure.canvas.draw_idle()
    pause()


def close(env) -> None:
    """Close the env's window, if open, and drop its canvas."""
    if env._window is not None:
        import matplotlib.pyplot as plt

        plt.close(env._window[0])
        env._window = None
    env._canvas = None


# --------------------------------------------------------------------------------------------
# The rasteriser (discs, rings and polylines into uint8 frames)
# --------------------------------------------------------------------------------------------

_GREY = np.array([190, 190, 190], dtype=np.uint8)
_DARK_GREY = np.array([110, 110, 110], dtype=np.uint8)
_GREEN = np.array([40, 160, 60], dtype=np.uint8)
_PALE_GREEN = np.array([160, 215, 170], dtype=np.uint8)
_BLUE = np.array([40, 90, 210], dtype=np.uint8)
_RED = np.array([215, 50, 40], dtype=np.uint8)
_DARK_RED = np.array([120, 20, 20], dtype=np.uint8)
#: Half-width of the view, in amplitudes of the reach.
_VIEW = 1.25
#: Orthographic projection of 3-D reaches: screen right and screen up (azimuth 30 deg,
#: elevation 20 deg), orthonormal rows.
_AZIMUTH, _ELEVATION = math.radians(30.0), math.radians(20.0)
_PROJECTION = (
    (-math.sin(_AZIMUTH), math.cos(_AZIMUTH), 0.0),
    (
        -math.sin(_ELEVATION) * math.cos(_AZIMUTH),
        -math.sin(_ELEVATION) * math.sin(_AZIMUTH),
        math.cos(_ELEVATION),
    ),
)
#: Polylines of more samples than this are drawn with numpy, shorter ones in plain Python.
_SHORT_POLYLINE = 64
#: Pixel offsets (x, y) of the block that each sample of a polyline sets, by line width.
_BLOCKS = {width: [(ox, oy) for oy in range(width) for ox in range(width)] for width in (1, 2)}


class Canvas:
    """The frames of one episode: a background holding the lines and the path drawn so far.

    Each frame adds the path's new segments to the background, copies it and stamps the
    targets and the hand on the copy (discs precomputed as pixel offsets), so a frame costs
    about the same at every step. Positions become pixels in plain Python (a few points a
    frame: cheaper than numpy's per-call cost).
    """

    def __init__(self, env, trajectory: list):
        self.trajectory = trajectory
        self.height, self.width = height, width = env._height, env._width
        self.dim = env._dim
        self.start = [float(value) for value in env._start]
        first_target = trajectory[0][2]
        self.first_target = first_target
        self.amplitude = math.dist(first_target, self.start)
        self.scale = min(width, height) / (2 * _VIEW * self.amplitude)  # pixels per metre
        self.cx, self.cy = (width - 1) / 2, (height - 1) / 2
        size = min(width, height)
        self.line_width = 2 if size >= 128 else 1
        target_radius = max(3.0, 0.03 * size)
        self.target = _stamp(target_radius, width)
        self.old_target = _stamp(target_radius, width, hole=0.6 * target_radius)
        self.hand = _stamp(max(2.0, 0.022 * size), width)
        background = np.full((height, width, 3), 255, dtype=np.uint8)  # white
        start, target = self.pixel(self.start), self.pixel(first_target)
        _polyline(background, [start, target], _GREY, 1)
        _stamp(max(2.0, 0.012 * size), width).put(background, start, _DARK_GREY)
        self.background = background
        self.drawn = 1  # samples of the path drawn into the background

    def offset(self, vector) -> tuple[float, float]:
        """Pixel displacement (x right, y down) of a vector (dim,) in metres."""
        scale = self.scale
        if self.dim == 1:
            return vector[0] * scale, 0.0
        if self.dim == 2:
            return vector[0] * scale, -vector[1] * scale
        (a, b, c), (d, e, f) = _PROJECTION
        x, y, z = vector
        return (a * x + b * y + c * z) * scale, -(d * x + e * y + f * z) * scale

    def pixel(self, point) -> tuple[float, float]:
        """Pixel coordinates (x, y) of a position (dim,) in metres."""
        dx, dy = self.offset([p - s for p, s in zip(point, self.start)])
        return self.cx + dx, self.cy + dy

    def frame(self, env) -> np.ndarray:
        samples = self.trajectory
        hand = self.pixel([axis[0] for axis in env._z])
        if len(samples) > self.drawn:
            path = [self.pixel([axis[0] for axis in z]) for z, _, _ in samples[self.drawn - 1 :]]
            _polyline(self.background, path, _BLUE, self.line_width)
            self.drawn = len(samples)
        frame = self.background.copy()
        if env._target != self.first_target:  # after a jump: the pre-jump target as a ring
            self.old_target.put(frame, self.pixel(self.first_target), _PALE_GREEN)
        self.target.put(frame, self.pixel(env._target), _GREEN)
        offset = env._k - 1 - env._pulse_step
        if env._pulse_step >= 0 and 0 <= offset < len(env._pulse):  # pushed over the last step
            dx, dy = self.offset([0.3 * self.amplitude * w for w in env._pulse_direction])
            _polyline(frame, [hand, (hand[0] + dx, hand[1] + dy)], _DARK_RED, self.line_width)
        self.hand.put(frame, hand, _RED)
        return frame


class _Stamp:
    """A disc (or the ring outside radius ``hole``) of pixels, to paint at any centre."""

    def __init__(self, radius: float, width: int, hole: float = 0.0):
        self.half = half = math.ceil(radius)
        offsets = np.arange(-half, half + 1)
        squared = offsets[None, :] ** 2 + offsets[:, None] ** 2
        mask = squared <= radius * radius
        if hole > 0:
            mask &= squared > hole * hole
        self.mask = mask
        dy, dx = np.nonzero(mask)
        self.flat = (dy - half) * width + (dx - half)  # offsets in a row-major frame

    def put(self, frame: np.ndarray, centre: tuple[float, float], colour: np.ndarray) -> None:
        """Paint the stamp in ``colour`` on the pixel nearest ``centre`` (x, y), clipped."""
        height, width = frame.shape[:2]
        half = self.half
        x, y = round(centre[0]), round(centre[1])
        if half <= x < width - half and half <= y < height - half:
            frame.reshape(-1, 3)[self.flat + (y * width + x)] = colour
            return
        x0, y0 = max(x - half, 0), max(y - half, 0)
        x1, y1 = min(x + half + 1, width), min(y + half + 1, height)
        if x0 < x1 and y0 < y1:
            mask = self.mask[y0 - y + half : y1 - y + half, x0 - x + half : x1 - x + half]
            np.copyto(frame[y0:y1, x0:x1], colour, where=mask[:, :, None])


@lru_cache(maxsize=64)
def _stamp(radius: float, width: int, hole: float = 0.0) -> _Stamp:
    return _Stamp(radius, width, hole)


def _polyline(frame: np.ndarray, points: list, colour: np.ndarray, width: int) -> None:
    """Draw the segments through ``points`` ((x, y) pixels), ``width`` (1 or 2) pixels thick.

    Every segment is sampled at least once per pixel along its longer axis; each sample sets
    a ``width`` x ``width`` block. Pixels outside the frame are dropped.
    """
    counts = [
        max(math.ceil(max(abs(bx - ax), abs(by - ay))), 1)
        for (ax, ay), (bx, by) in zip(points, points[1:])
    ]
    block = _BLOCKS[width]
    height, frame_width = frame.shape[:2]
    if sum(counts) > _SHORT_POLYLINE:
        samples = _polyline_samples(np.asarray(points, dtype=np.float64), np.array(counts))
        corner = np.rint(samples - (width - 1) / 2).astype(np.int64)
        pixels = (corner[:, None, :] + np.array(block)[None, :, :]).reshape(-1, 2)
        xs, ys = pixels[:, 0], pixels[:, 1]
        keep = (xs >= 0) & (xs < frame_width) & (ys >= 0) & (ys < height)
        frame[ys[keep], xs[keep]] = colour
        return
    shift = (width - 1) / 2
    corners = [
        # the arithmetic of _polyline_samples, so both paths give the same pixels
        (round(ax + (bx - ax) * (i / count) - shift), round(ay + (by - ay) * (i / count) - shift))
        for ((ax, ay), (bx, by)), count in zip(zip(points, points[1:]), counts)
        for i in range(count)
    ]
    corners.append((round(points[-1][0] - shift), round(points[-1][1] - shift)))
    flat = [
        (y + oy) * frame_width + x + ox
        for x, y in corners
        for ox, oy in block
        if 0 <= x + ox < frame_width and 0 <= y + oy < height
    ]
    frame.reshape(-1, 3)[flat] = colour


def _polyline_samples(points: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """``counts[i]`` evenly spaced samples of each segment i of ``points``, then the last point."""
    a, delta = points[:-1], np.diff(points, axis=0)
    segment = np.repeat(np.arange(len(counts)), counts)
    fraction = np.arange(segment.size) - np.repeat(np.cumsum(counts) - counts, counts)
    samples = a[segment] + delta[segment] * (fraction / counts[segment])[:, None]
    return np.concatenate([samples, points[-1:]])


def open_window(frame: np.ndarray, fps: float):
    """A matplotlib window showing ``frame``: (figure, image, pause)."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise RuntimeError(
            "render_mode='human' needs a display (DISPLAY and WAYLAND_DISPLAY are unset); "
            "use render_mode='rgb_array'"
        )
    import matplotlib
    import matplotlib.pyplot as plt

    backend = matplotlib.get_backend().lower()
    if backend in {"agg", "cairo", "pdf", "pgf", "ps", "svg", "template"}:
        raise RuntimeError(
            f"render_mode='human' needs an interactive matplotlib backend, got {backend!r} "
            "(install a GUI toolkit such as tkinter, or use render_mode='rgb_array')"
        )
    plt.ion()
    figure, axes = plt.subplots()
    axes.set_axis_off()
    image = axes.imshow(frame)
    figure.tight_layout()
    return figure, image, partial(plt.pause, 1.0 / fps)
