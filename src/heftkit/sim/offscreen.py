"""Offscreen OpenGL for MuJoCo frames: ask for the EGL back end, and say if it works here.

MuJoCo picks its OpenGL back end from ``MUJOCO_GL`` when :mod:`mujoco` is first imported
in a process; offscreen rendering without a display needs ``egl`` (GPU or Mesa's software
EGL on the CPU). This module imports nothing heavy, so the CLI can set it up before any
worker imports MuJoCo.
"""

from __future__ import annotations

import os

__all__ = ["OFFSCREEN_GL", "offscreen_problem", "use_offscreen_gl"]

#: The OpenGL back end MuJoCo renders offscreen with (no display needed).
OFFSCREEN_GL = "egl"


def use_offscreen_gl() -> None:
    """Ask MuJoCo for its offscreen (EGL) back end unless ``MUJOCO_GL`` already names one;
    it only takes effect if :mod:`mujoco` has not been imported in this process yet."""
    os.environ.setdefault("MUJOCO_GL", OFFSCREEN_GL)


def offscreen_problem() -> str | None:
    """Why offscreen frames cannot be rendered in this process (one line), or None.

    Renders one frame of a one-sphere scene. Call :func:`use_offscreen_gl` before the first
    ``import mujoco`` for the EGL back end."""
    try:
        import mujoco

        model = mujoco.MjModel.from_xml_string(
            '<mujoco><worldbody><geom type="sphere" size="0.1"/></worldbody></mujoco>'
        )
        renderer = mujoco.Renderer(model, 16, 16)
        try:
            data = mujoco.MjData(model)
            mujoco.mj_forward(model, data)
            renderer.update_scene(data)
            renderer.render()
        finally:
            renderer.close()
    except Exception as exc:  # any GL failure (missing library, no device) means no frames
        gl = os.environ.get("MUJOCO_GL", "(unset)")
        return f"offscreen rendering is not available (MUJOCO_GL={gl}): {exc}".splitlines()[0]
    return None
