"""Rendering of the two-joint arm (:class:`envs.arm_reach.ArmReachEnv`) with MuJoCo.

:func:`select_gl_backend` picks the headless OpenGL backend before MuJoCo is imported and
:func:`offscreen_renderer` builds a ``mujoco.Renderer`` that works headless;
:func:`render_rgb` returns the top camera's frame (``render_mode="rgb_array"``),
:func:`render_human` updates MuJoCo's passive viewer (``render_mode="human"``), both with the
start-target line and the hand's path drawn by :func:`draw_paths`, and :func:`close` closes
them. The env keeps the renderer in ``env._renderer`` and the viewer in ``env._viewer``.
Importing this module does not import MuJoCo.
"""

from __future__ import annotations

import ctypes
import importlib
import os
import sys
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import mujoco


def select_gl_backend() -> str | None:
    """Set ``MUJOCO_GL`` for headless rendering unless the user or an earlier import decided.

    On Linux, when ``MUJOCO_GL`` is unset and MuJoCo is not imported yet: ``egl`` if libEGL
    loads, else ``osmesa`` if libOSMesa loads (MuJoCo picks its OpenGL backend once, at import).
    Returns the value of ``MUJOCO_GL`` afterwards (None if unset).
    """
    if "MUJOCO_GL" in os.environ or sys.platform != "linux" or "mujoco" in sys.modules:
        return os.environ.get("MUJOCO_GL")
    for backend, library in (("egl", "libEGL.so.1"), ("osmesa", "libOSMesa.so")):
        try:
            ctypes.CDLL(library)
        except OSError:
            continue
        os.environ["MUJOCO_GL"] = backend
        return backend
    return None


def _mujoco():
    select_gl_backend()
    import mujoco

    return mujoco


def offscreen_renderer(model: mujoco.MjModel, height: int, width: int):
    """A ``mujoco.Renderer`` that works headless: EGL, else OSMesa, when GLFW has no display.

    MuJoCo picks its OpenGL backend when it is imported (``MUJOCO_GL``). When that is GLFW (no
    ``MUJOCO_GL``: MuJoCo was imported before this module could set it) and there is no
    display, the renderer is built with MuJoCo's EGL context instead, then OSMesa's; GLFW is
    not tried there, because a failed GLFW context leaves the process unable to create any
    other. Raises ``RuntimeError`` listing every failure.
    """
    mujoco = _mujoco()
    try:
        from mujoco.rendering.classic import gl_context  # the module Renderer reads (>= 3.3)
    except ImportError:  # pragma: no cover  (older MuJoCo)
        from mujoco import gl_context

    chosen = getattr(gl_context, "_MUJOCO_GL", os.environ.get("MUJOCO_GL", "")).lower()
    display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    if chosen not in ("", "glfw", "enable", "enabled", "on", "true", "1") or display:
        try:
            return mujoco.Renderer(model, height, width)
        except Exception as error:  # noqa: BLE001  (report the backend's own failure)
            raise RuntimeError(
                f"MuJoCo's renderer failed with MUJOCO_GL={chosen!r}: {error}"
            ) from error
    failures = []
    for backend in ("egl", "osmesa"):
        try:
            context = importlib.import_module(f"mujoco.{backend}").GLContext
            default = gl_context.GLContext
            gl_context.GLContext = context  # Renderer reads it at construction only
            try:
                return mujoco.Renderer(model, height, width)
            finally:
                gl_context.GLContext = default
        except Exception as error:  # noqa: BLE001  (any backend failure: try the next one)
            failures.append(f"{backend}: {error}")
    raise RuntimeError(
        "no OpenGL backend can render headless; set MUJOCO_GL=egl (or osmesa) before "
        "MuJoCo is imported. Tried: " + "; ".join(failures)
    )


def render_rgb(env) -> np.ndarray:
    """The top camera's frame of ``env`` now, with the paths; builds the renderer once."""
    if env._renderer is None:
        env._renderer = offscreen_renderer(env.model, env._height, env._width)
    renderer = env._renderer
    renderer.update_scene(env.data, camera="top")
    draw_paths(env, renderer.scene)
    return renderer.render()


def render_human(env) -> None:
    """Sync MuJoCo's passive viewer with ``env`` and the paths; opens it at the first call."""
    if env._viewer is None:
        if sys.platform == "linux" and not (
            os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        ):
            raise RuntimeError("render_mode='human' needs a display; use 'rgb_array'")
        import mujoco.viewer

        env._viewer = mujoco.viewer.launch_passive(
            env.model, env.data, show_left_ui=False, show_right_ui=False
        )
    viewer = env._viewer
    with viewer.lock():
        viewer.user_scn.ngeom = 0
        draw_paths(env, viewer.user_scn)
    viewer.sync()


def draw_paths(env, scene) -> None:
    """Add the straight start-target line (grey) and the hand's path so far (blue)."""
    mujoco = env._mujoco
    if not hasattr(env, "_trajectory"):
        return  # nothing to draw before the first reset
    z = 0.03  # above the arm's capsules (radius 0.025) so the path stays visible
    lines = [((env._start[0], env._start[1]), env._target, 0.002, _GREY)]
    points = [(row[0], row[1]) for row in env._trajectory]
    lines += [(a, b, 0.003, _BLUE) for a, b in zip(points, points[1:])]
    for a, b, width, rgba in lines:
        if scene.ngeom >= scene.maxgeom:
            break
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, _ZERO3, _ZERO3, _EYE9, rgba)
        mujoco.mjv_connector(
            geom,
            mujoco.mjtGeom.mjGEOM_CAPSULE,
            width,
            np.array([a[0], a[1], z]),
            np.array([b[0], b[1], z]),
        )
        scene.ngeom += 1


def close(env) -> None:
    """Close the env's renderer and viewer, if open."""
    if env._renderer is not None:
        env._renderer.close()
        env._renderer = None
    if env._viewer is not None:
        env._viewer.close()
        env._viewer = None


_ZERO3 = np.zeros(3)
_EYE9 = np.eye(3).ravel()
_GREY = np.array([0.5, 0.5, 0.5, 0.8], dtype=np.float32)
_BLUE = np.array([0.1, 0.3, 0.9, 1.0], dtype=np.float32)
