"""Showing a baked atlas through MuJoCo's classic renderer, and reading linear radiance back.

MuJoCo textures are 8-bit, so the atlas is stored with a log encoding over :data:`STOPS` stops:
code 0 is black, codes 1..255 are ``L_MIN * 2 ** ((c - 1) / 254 * STOPS)`` (``L_MIN`` =
:data:`L_MAX` / 2**STOPS). Baked geometry is drawn emission-only (all MuJoCo lights and the
headlight off, the atlas material has emission 1 and white rgba), so a pixel's colour is the
filtered code; :data:`DECODE` maps codes back to linear radiance (float32). Bilinear filtering
interpolates the codes (log radiance) between texels.

Switching variants writes new codes into ``model.tex_data`` (:func:`show_atlas`) and bumps a
per-model generation that :class:`~sim.render.renderer.PanoramaRenderer` checks before each render
(then re-uploads the texture with ``mujoco.mjr_uploadTexture``): no rebuild.
"""

from __future__ import annotations

import weakref

import mujoco
import numpy as np

from sim.light.atlas import ATLAS_TEXTURE

STOPS = 16.0
L_MAX = 64.0
L_MIN = L_MAX / 2.0**STOPS
DECODE = np.concatenate([[0.0], L_MIN * 2.0 ** (np.arange(255) / 254.0 * STOPS)]).astype(np.float32)
DECODE.setflags(write=False)

_generation: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def encode(radiance: np.ndarray) -> np.ndarray:
    """uint8 codes of linear ``radiance`` (any shape, >= 0); values above :data:`L_MAX` clip."""
    r = np.asarray(radiance, dtype=np.float64)
    if (r < 0).any() or not np.isfinite(r).all():
        raise ValueError("radiance must be finite and >= 0")
    c = np.round(np.log2(np.maximum(r, L_MIN) / L_MIN) / STOPS * 254.0) + 1.0
    c = np.where(r < L_MIN / 2, 0.0, np.clip(c, 1, 255))
    return c.astype(np.uint8)


def decode(codes: np.ndarray) -> np.ndarray:
    """float32 linear radiance of uint8 ``codes`` (any shape): a table lookup."""
    if codes.dtype != np.uint8:
        raise TypeError(f"codes must be uint8, got {codes.dtype}")
    return DECODE[codes]


def atlas_texture(model: mujoco.MjModel) -> int:
    """Texture id of the atlas in ``model``, -1 if the model has none (classic lighting)."""
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXTURE, ATLAS_TEXTURE)


def is_baked(model: mujoco.MjModel) -> bool:
    """Whether ``model`` was built with ``lighting: baked`` (it holds the atlas texture)."""
    return atlas_texture(model) >= 0


def generation(model: mujoco.MjModel) -> int:
    """How many times :func:`show_atlas` wrote ``model``'s atlas (renderers re-upload on change)."""
    return _generation.get(model, 0)


def lights_off(model: mujoco.MjModel) -> None:
    """Switch every MuJoCo light off and zero the headlight's colours (baked geometry is
    emission-only). The headlight stays active: without it OpenGL's default global ambient of 0.2
    would add ~29 % of each colour, and the shown codes would not be the atlas's."""
    model.light_active[:] = 0
    model.vis.headlight.active = 1
    model.vis.headlight.ambient[:] = 0.0
    model.vis.headlight.diffuse[:] = 0.0
    model.vis.headlight.specular[:] = 0.0


def show_atlas(model: mujoco.MjModel, atlas: np.ndarray) -> None:
    """Write float16/float32 linear-radiance ``atlas`` [H, W, 3] into the model's atlas texture
    (log-encoded) and switch the lights off; renderers pick it up on their next render."""
    tex = atlas_texture(model)
    if tex < 0:
        raise ValueError("the model has no baked atlas texture: build it with lighting='baked'")
    h, w = int(model.tex_height[tex]), int(model.tex_width[tex])
    if atlas.shape != (h, w, 3):
        raise ValueError(f"atlas must have shape {(h, w, 3)} for this model, got {atlas.shape}")
    adr = int(model.tex_adr[tex])
    model.tex_data[adr: adr + h * w * 3] = encode(atlas).reshape(-1)
    lights_off(model)
    _generation[model] = generation(model) + 1


def upload_if_changed(model: mujoco.MjModel, con: mujoco.MjrContext, seen: int) -> int:
    """Re-upload the atlas to GL context ``con`` when its generation differs from ``seen``;
    return the current generation (the caller keeps it). The context must be current."""
    g = generation(model)
    if g != seen:
        tex = atlas_texture(model)
        if tex >= 0:
            mujoco.mjr_uploadTexture(model, con, tex)
            _no_mipmaps(int(con.texture[tex]))
    return g


def _no_mipmaps(gl_name: int) -> None:
    """Sample the atlas texture without mipmaps: a mipmap level averages neighbouring charts of
    the atlas (unrelated surfaces: a sunlit roof next to a wall), which shows as bright specks."""
    from OpenGL import GL  # bound to the renderer's platform by sim.render.gl_context

    GL.glBindTexture(GL.GL_TEXTURE_2D, gl_name)
    GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER, GL.GL_LINEAR)
    GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAG_FILTER, GL.GL_LINEAR)
    GL.glBindTexture(GL.GL_TEXTURE_2D, 0)


QUICK_EXPOSURE = 2.0  # quick-look gain: linear radiance 0.5 maps to full scale before the curve


def quick_look(radiance: np.ndarray, equalize: bool = False, dtype: str = "uint8",
               exposure: float = QUICK_EXPOSURE) -> np.ndarray:
    """Simple display mapping of linear radiance: ``exposure`` gain, clip, sRGB curve; uint8 or
    float32 in [0, 1] (``dtype``). A stand-in for the photometric camera model (sim.camera)."""
    if dtype not in ("uint8", "float32"):
        raise ValueError(f"dtype must be 'uint8' or 'float32', got {dtype!r}")
    x = np.clip(np.asarray(radiance, dtype=np.float32) * np.float32(exposure), 0.0, 1.0)
    srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055).astype(np.float32)
    if equalize or dtype == "uint8":
        img = np.round(srgb * 255.0).astype(np.uint8)
        if equalize:
            import cv2

            if img.ndim == 2:
                img = cv2.equalizeHist(img)
            else:
                ycc = cv2.cvtColor(img, cv2.COLOR_RGB2YCrCb)
                ycc[..., 0] = cv2.equalizeHist(np.ascontiguousarray(ycc[..., 0]))
                img = cv2.cvtColor(ycc, cv2.COLOR_YCrCb2RGB)
        return img if dtype == "uint8" else img.astype(np.float32) / np.float32(255.0)
    return srgb
