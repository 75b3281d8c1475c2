"""Panorama renderer: five cube faces into one offscreen buffer, one ``cv2.remap`` per output.

Typical use::

    renderer = PanoramaRenderer(model, names)          # names from cube_rig.add_cube_cameras
    mujoco.mj_forward(model, data)
    pano = renderer.render(data, "pano288")           # uint8 [48, 288]
    out = renderer.render_many(data, ["pano384", "fisheye"])

Variants without a new renderer: everything MuJoCo reads from ``MjModel`` at render time can be
changed between calls -- lights on/off (``model.light_active``), light colours and intensities
(``light_diffuse``/``light_ambient``/``light_specular``/``light_intensity``), positions, geom and
material colours (``geom_rgba``, ``mat_rgba``, ``mat_emission``), body poses (via ``data``). Only
changed *texture pixels*, meshes or height fields must be re-uploaded:
:meth:`PanoramaRenderer.upload_texture` (``mujoco.mjr_uploadTexture``) etc.

The renderer writes to the model it is given: ``vis.global_.offwidth/offheight`` (enlarged to hold
five faces if needed), ``vis.quality.offsamples = 0`` (MSAA off) and, with shadows,
``vis.quality.shadowsize`` (default 512: MuJoCo re-renders the shadow map for each of the 5 faces,
so its cost scales with the map's area -- about 24 ms per panorama at 512, 44 ms at 1024 on one
llvmpipe core). During a shadowed render only the first active light that casts shadows (else the
first active light) keeps ``light_castshadow``; the others are restored after the render. Without
shadows the scene flag ``mjRND_SHADOW`` is off, so no shadow maps are drawn at all.

Note: MuJoCo's native renderer supports only spot and directional lights (point lights render as
unlit), and fixed-function GL multiplies a spot light's *ambient* term by its cone too; use the
headlight's ambient (or a directional light) for uniform ambient light.
"""

from __future__ import annotations

from typing import Any

import cv2
import mujoco
import numpy as np

from sim.camera.models import CameraModel, EquidistantFisheye
from sim.camera.prefilter import PREFILTER_SIZE, FootprintPrefilter
from sim.light.display import DECODE, is_baked, quick_look, upload_if_changed
from sim.render.cube_rig import buffer_size
from sim.render.culling import CULLED_TYPES as _CULLED
from sim.render.culling import FaceCuller, rect_bounds
from sim.render.gl_context import GLContext, create_context
from sim.render.remap_maps import MapCache, RemapMap, face_read_rects, padded_format
from vpr.data.formats import PanoramaFormat, get_format

__all__ = ["PanoramaRenderer", "FISHEYE"]

FISHEYE = "fisheye"
_PAD = 3  # rows of margin rendered above and below a panorama for the prefilter
_OBJ_GEOM = int(mujoco.mjtObj.mjOBJ_GEOM)
_DECOR = int(mujoco.mjtCatBit.mjCAT_DECOR)
_OPAQUE = 0.995  # mjr_render draws a geom with a smaller alpha in its transparent pass


def _into(view: np.ndarray, result: np.ndarray) -> None:
    """Make sure an OpenCV call given ``dst=view`` left its ``result`` in ``view`` (it writes in
    place when the view fits, else returns a new array)."""
    if result is not view:
        view[...] = result


def _equalize(img: np.ndarray) -> np.ndarray:
    if img.ndim == 2:
        return cv2.equalizeHist(img)
    ycc = cv2.cvtColor(img, cv2.COLOR_RGB2YCrCb)
    ycc[..., 0] = cv2.equalizeHist(np.ascontiguousarray(ycc[..., 0]))
    return cv2.cvtColor(ycc, cv2.COLOR_YCrCb2RGB)


class PanoramaRenderer:
    """Render panoramas and fisheye images from five cube cameras of one MuJoCo model.

    Args:
        model: the compiled model (holds the five cameras).
        camera_names: the five names returned by :func:`sim.render.cube_rig.add_cube_cameras`,
            in face order (up, front, left, back, right).
        camera: fisheye model for ``"fisheye"`` output; ``None`` = 185 deg equidistant 480x480.
        face_size: edge of each cube face in pixels (128 is plenty for 384-wide panoramas).
        shadows: render shadows (one light, small shadow map; several times slower).
        backend: GL backend (``"egl"``, ``"osmesa"``, ``None`` = automatic).
        shadowsize: shadow map size used when ``shadows`` is on.
        cull: skip, per face, the geoms wholly outside that face's view
            (:mod:`sim.render.culling`; the same pixels, less GL work); always off with shadows.
            The geoms' extents are read from ``model`` here: poses may change between renders,
            geom sizes and mesh vertices must not (create a new renderer, or pass False).
        crop_faces: with culling, a render for one output (``region``, see :meth:`render_cube`)
            draws each face only over the rectangle of pixels that output reads: an off-axis part
            of the face's frustum with a viewport of that rectangle, about half the fragments of
            a pano288 render. The pixels read equal the full face's but for rasterisation
            rounding, which flips a few edge pixels (about 0.03 % of them); off by default (the
            robot's renderer in :class:`sim.envs.robot_world.RobotWorld` turns it on).
    """

    def __init__(self, model: mujoco.MjModel, camera_names: list[str],
                 camera: CameraModel | None = None, face_size: int = 128, shadows: bool = False,
                 backend: str | None = None, shadowsize: int = 512, cull: bool = True,
                 crop_faces: bool = False) -> None:
        if len(camera_names) != 5:
            raise ValueError(f"camera_names must hold the 5 cube cameras, got {len(camera_names)}")
        if not 8 <= int(face_size) <= 2048:
            raise ValueError(f"face_size must lie in [8, 2048] pixels, got {face_size}")
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, n) for n in camera_names]
        missing = [n for n, i in zip(camera_names, ids, strict=True) if i < 0]
        if missing:
            raise ValueError(f"camera_names: cameras {missing} are not in the model")
        fovy = {round(float(model.cam_fovy[i]), 6) for i in ids}
        if len(fovy) != 1:
            raise ValueError(f"camera_names: the 5 cameras must share one fovy, got {sorted(fovy)}")
        self.model = model
        self.camera = camera if camera is not None else EquidistantFisheye()
        self.face_size = int(face_size)
        self.shadows = bool(shadows)
        self.fovy_deg = fovy.pop()
        self._cam_ids = ids
        self._culler = FaceCuller(model, ids, self.fovy_deg) if cull and not self.shadows else None
        self.crop_faces = bool(crop_faces)
        #: geoms each face skipped in the last cube render (int ``[5]``; zeros without culling)
        self.culled = np.zeros(5, dtype=np.int64)
        self._regions: dict[int, tuple[RemapMap, np.ndarray, list[tuple[slice, slice]], np.ndarray]] = {}
        self._named: dict[tuple[str, int], tuple[RemapMap, bool, int]] = {}
        w, h = buffer_size(self.face_size)
        vis = model.vis
        vis.global_.offwidth = max(int(vis.global_.offwidth), w)
        vis.global_.offheight = max(int(vis.global_.offheight), h)
        vis.quality.offsamples = 0
        if self.shadows:
            vis.quality.shadowsize = int(shadowsize)
        self._gl: GLContext | None = create_context(vis.global_.offwidth, vis.global_.offheight,
                                                    backend)
        self.backend = self._gl.backend
        self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_50)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._scn = mujoco.MjvScene(model, maxgeom=max(1000, 4 * model.ngeom + 100))
        self._opt = mujoco.MjvOption()
        # Colour and depth: groups 0-2 (2 = merged visual meshes, sim.world.batching); group 3
        # holds the original primitives of merged geoms (and hidden parts), shown only for
        # segmentation so that it reports their geom ids.
        self._opt.geomgroup[:] = [1, 1, 1, 0, 0, 0]
        self._pert = mujoco.MjvPerturb()
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        flags = self._scn.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.shadows
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        flags[mujoco.mjtRndFlag.mjRND_HAZE] = False
        flags[mujoco.mjtRndFlag.mjRND_FOG] = False
        s = self.face_size
        self._viewports = [mujoco.MjrRect(k * s, 0, s, s) for k in range(5)]
        self._full = mujoco.MjrRect(0, 0, w, h)
        self._rgb = np.zeros((h, w, 3), dtype=np.uint8)
        self._grey = np.zeros((h, w), dtype=np.uint8)
        self._depth = np.zeros((h, w), dtype=np.float32)
        self._maps = MapCache(self.face_size, self.fovy_deg)
        # Ray length per buffer pixel relative to the depth along the face's axis.
        t = np.tan(np.deg2rad(self.fovy_deg) / 2.0)
        a = ((np.arange(s) + 0.5) / s * 2.0 - 1.0) * t
        self._ray_factor = np.tile(np.sqrt(1.0 + a[None, :] ** 2 + a[:, None] ** 2), (1, 5))
        self.timings = {"cube_ms": 0.0, "read_ms": 0.0, "remap_ms": 0.0}
        # Baked lighting (sim.light): the atlas texture is re-uploaded when a variant switch
        # rewrote it; colour renders then hold log-encoded radiance (render_linear decodes it).
        self.baked = is_baked(model)
        self._atlas_gen = -1
        self._lin = np.zeros((h, w, 3), dtype=np.float32)
        self._lin_grey = np.zeros((h, w), dtype=np.float32)
        self._prefilters: dict[tuple, FootprintPrefilter] = {}

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        """Free the GL resources (idempotent)."""
        if self._gl is not None:
            self._gl.make_current()
            self._con.free()
            self._gl.free()
            self._gl = None

    def __enter__(self) -> PanoramaRenderer:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def upload_texture(self, texid: int) -> None:
        """Re-upload texture ``texid`` after changing ``model.tex_data`` (not needed for colours)."""
        self._current()
        mujoco.mjr_uploadTexture(self.model, self._con, int(texid))

    def _current(self) -> None:
        if self._gl is None:
            raise RuntimeError("renderer is closed")
        self._gl.make_current()

    # ------------------------------------------------------------------ cube buffer
    def _draw_faces(self, data: mujoco.MjData, region: RemapMap | None = None) -> None:
        """Draw the five faces into the buffer; with ``region`` (the map of the one output that
        will be read from it) only what that map reads is guaranteed (see :meth:`render_cube`)."""
        m, scn, cam = self.model, self._scn, self._cam
        if self.baked:
            self._atlas_gen = upload_if_changed(m, self._con, self._atlas_gen)
        cast = None
        if self.shadows and m.nlight:
            cast = m.light_castshadow.copy()
            on = np.flatnonzero(m.light_active.astype(bool) & cast.astype(bool))
            if on.size == 0:
                on = np.flatnonzero(m.light_active.astype(bool))
            m.light_castshadow[:] = 0
            if on.size:
                m.light_castshadow[on[0]] = 1
        try:
            # One mjv_updateScene collects the geoms; the other faces only swap the camera
            # (mjv_updateCamera) -- bit-identical to a full update per face, and cheaper.
            # Each face skips the geoms wholly outside its view (self._culler), or outside the
            # part of it that ``region`` reads; a face it does not read is not drawn.
            bounds = self._sampled(region)
            crop = self._reads(region)[2] if self.crop_faces and bounds is not None else None
            cam.fixedcamid = self._cam_ids[0]
            mujoco.mjv_updateScene(m, data, self._opt, self._pert, cam, mujoco.mjtCatBit.mjCAT_ALL, scn)
            geoms, outside = self._outside(data, bounds)
            self.culled = np.zeros(5, np.int64) if outside is None else outside.sum(axis=1)
            with FaceCuller.hiding(geoms) as hide:
                for k, cid in enumerate(self._cam_ids):
                    if bounds is not None and np.isnan(bounds[k]).any():
                        continue
                    if k:
                        cam.fixedcamid = cid
                        mujoco.mjv_updateCamera(m, data, cam, scn)
                    if outside is not None:
                        hide(outside[k])
                    viewport = self._viewports[k] if crop is None else self._crop_face(k, crop[k])
                    if viewport is not None:
                        mujoco.mjr_render(viewport, scn, self._con)
        finally:
            if cast is not None:
                m.light_castshadow[:] = cast

    def _crop_face(self, k: int, rect: np.ndarray) -> mujoco.MjrRect | None:
        """Narrow the scene's cameras (after their update for face ``k``) to the part of the
        frustum behind the face pixels ``rect`` = ``(c0, c1, r0, r1)`` and return the viewport of
        those pixels; None when the rectangle is empty. ``mjr_render`` draws through the mean of
        the two (mono: equal) scene cameras and takes the half width from the viewport's aspect
        ratio (``frustum_width`` 0), so the centre, bottom and top set it all."""
        c0, c1, r0, r1 = (int(v) for v in rect)
        if c1 <= c0 or r1 <= r0:
            return None
        s = self.face_size
        for gl in (self._scn.camera[0], self._scn.camera[1]):
            bottom, extent = gl.frustum_bottom, gl.frustum_top - gl.frustum_bottom  # square face
            left = gl.frustum_center - 0.5 * extent
            gl.frustum_center = left + extent * (c0 + c1) / (2 * s)
            gl.frustum_bottom = bottom + extent * r0 / s
            gl.frustum_top = bottom + extent * r1 / s
        return mujoco.MjrRect(k * s + c0, r0, c1 - c0, r1 - r0)

    def _reads(self, rmap: RemapMap) -> tuple[np.ndarray, list[tuple[slice, slice]], np.ndarray]:
        """What ``rmap`` reads of the buffer, cached per map: per-face bounds
        (:func:`~sim.render.culling.rect_bounds`), the buffer rectangles ``(rows, columns)``
        that hold every pixel it reads (side by side faces with the same rows merged), and the
        per-face rectangles themselves (int64 ``[5, 4]``, :func:`~sim.render.remap_maps.face_read_rects`)."""
        key = id(rmap)
        if key not in self._regions:  # the map is kept with them, so its id stays unique
            s = self.face_size
            read = face_read_rects(rmap.map1, s)
            rects: list[list[int]] = []
            for k, (c0, c1, r0, r1) in enumerate(read.tolist()):
                if c1 <= c0:
                    continue
                if rects and rects[-1][1] == k * s + c0 and rects[-1][2:] == [r0, r1]:
                    rects[-1][1] = k * s + c1
                else:
                    rects.append([k * s + c0, k * s + c1, r0, r1])
            slices = [(slice(r0, r1), slice(c0, c1)) for c0, c1, r0, r1 in rects]
            bounds = rect_bounds(read, s, self.fovy_deg)
            self._regions[key] = (rmap, bounds, slices, read)
        return self._regions[key][1:]

    def _sampled(self, region: RemapMap | None) -> np.ndarray | None:
        """Per-face bounds of the pixels ``region`` reads (:meth:`_reads`), or None (no region, or
        no culling)."""
        if region is None or self._culler is None:
            return None
        return self._reads(region)[0]

    def _outside(self, data: mujoco.MjData, bounds: np.ndarray | None = None
                 ) -> tuple[list, np.ndarray | None]:
        """(the scene's opaque model geoms that may be culled, bool ``[5, n]``: wholly outside face k,
        or outside its ``bounds`` ``[5, 4]``), or ``([], None)`` without culling; after
        ``mjv_updateScene``."""
        if self._culler is None:
            return [], None
        geoms, ids = [], []
        for g in self._scn.geoms[:self._scn.ngeom]:
            if (g.objtype == _OBJ_GEOM and g.category != _DECOR and g.type in _CULLED
                    and g.rgba[3] >= _OPAQUE):
                geoms.append(g)
                ids.append(g.objid)
        if not ids:
            return [], None
        znear = self._scn.camera[0].frustum_near
        return geoms, self._culler.outside(data, np.array(ids, dtype=np.int64), znear, bounds)

    def render_cube(self, data: mujoco.MjData, region: RemapMap | None = None) -> np.ndarray:
        """Render the five faces; uint8 ``[S, 5S, 3]`` RGB buffer, row 0 = bottom (a view, reused).

        ``region``: the map of the one output that will be remapped from this buffer (the single
        output renders pass it). Each face then also skips the geoms wholly outside the part of
        it that the map reads, and a face it reads nothing from is not drawn: the pixels the map
        reads are bit-identical to a full render, the others are not valid; with ``crop_faces``
        each face is drawn only over the rectangle the map reads (equal but for a few edge
        pixels). Without culling (``cull=False``, shadows) it has no effect."""
        self._current()
        t0 = cv2.getTickCount()
        self._draw_faces(data, region)
        t1 = cv2.getTickCount()
        mujoco.mjr_readPixels(self._rgb, None, self._full, self._con)
        t2 = cv2.getTickCount()
        f = 1e3 / cv2.getTickFrequency()
        self.timings["cube_ms"] = (t1 - t0) * f
        self.timings["read_ms"] = (t2 - t1) * f
        return self._rgb

    # ------------------------------------------------------------------ outputs
    def _target(self, fmt: str | PanoramaFormat | CameraModel, pad: int) -> tuple[RemapMap, bool, int]:
        """(map, is_panorama, channels) for ``fmt`` (cached for format names)."""
        if isinstance(fmt, str):
            key = (fmt, pad)
            if key not in self._named:
                if fmt == FISHEYE:
                    self._named[key] = self._maps.fisheye(self.camera), False, 3
                else:
                    f = get_format(fmt)
                    self._named[key] = self._maps.panorama(f, pad), True, f.channels
            return self._named[key]
        if isinstance(fmt, PanoramaFormat):
            return self._maps.panorama(fmt, pad), True, fmt.channels
        if isinstance(fmt, CameraModel):
            return self._maps.fisheye(fmt), False, 3
        raise ValueError(f"fmt must be a format name, 'fisheye' or a PanoramaFormat, got {fmt!r}")

    def prefilter(self, img: np.ndarray, fmt: str | PanoramaFormat | CameraModel, margin: int = 0
                  ) -> np.ndarray:
        """Paper 001's 7x7 camera-image prefilter applied to an image of ``fmt`` (any dtype).

        Panoramas: the footprint of a 7x7 box of this renderer's fisheye pixels
        (:class:`sim.camera.prefilter.FootprintPrefilter`; ``margin`` extra rows rendered above and
        below are used, then cropped; without them the end rows repeat). Fisheye images: a 7x7
        box (edge pixels repeated)."""
        if fmt == FISHEYE or isinstance(fmt, CameraModel):
            return cv2.blur(img, (PREFILTER_SIZE, PREFILTER_SIZE), borderType=cv2.BORDER_REPLICATE)
        f = fmt if isinstance(fmt, PanoramaFormat) else get_format(fmt)
        if margin:
            f = padded_format(f, margin)
        key = (f.name, f.width, f.elevations.tobytes())
        if key not in self._prefilters:
            self._prefilters[key] = FootprintPrefilter(f, self.camera, PREFILTER_SIZE)
        out = self._prefilters[key](img)
        return out[margin:-margin] if margin else out

    def _finish(self, img: np.ndarray, fmt: str | PanoramaFormat | CameraModel, pano: bool,
                prefilter: bool, equalize: bool, dtype: str) -> np.ndarray:
        if prefilter and pano:
            img = self.prefilter(img, fmt, _PAD)
        if equalize:
            img = _equalize(np.ascontiguousarray(img))
        if dtype == "float32":
            return img.astype(np.float32) * np.float32(1.0 / 255.0)
        return np.ascontiguousarray(img)

    def _remap(self, fmt: str | PanoramaFormat | CameraModel, prefilter: bool, equalize: bool,
               dtype: str) -> np.ndarray:
        """The display image of the last cube render: the classic renderer's colours, or a baked
        model's radiance through :func:`~sim.light.display.quick_look` (uint8, then filtered as
        a camera image is)."""
        if dtype not in ("uint8", "float32"):
            raise ValueError(f"dtype must be 'uint8' or 'float32', got {dtype!r}")
        t0 = cv2.getTickCount()
        rmap, pano, channels = self._target(fmt, _PAD if prefilter else 0)
        if self.baked:
            img = quick_look(self._remap_radiance(rmap, channels))
        else:
            src = self._rgb
            if channels == 1:
                cv2.cvtColor(self._rgb, cv2.COLOR_RGB2GRAY, dst=self._grey)
                src = self._grey
            img = rmap.remap(src)
        img = self._finish(img, fmt, pano, prefilter, equalize, dtype)
        self.timings["remap_ms"] = (cv2.getTickCount() - t0) * 1e3 / cv2.getTickFrequency()
        return img

    def render(self, data: mujoco.MjData, fmt: str | PanoramaFormat | CameraModel = "pano288", *,
               prefilter: bool = False, equalize: bool = False, dtype: str = "uint8") -> np.ndarray:
        """Render one image at the pose in ``data`` (call ``mj_forward`` first).

        Args:
            data: simulation state; camera poses come from ``data.cam_xpos/cam_xmat``.
            fmt: a format name (``"pano288"``, ``"pano384"``, ``"pano384full"``), a
                :class:`~vpr.data.formats.PanoramaFormat`, ``"fisheye"`` (raw image of the renderer's
                camera) or any :class:`~sim.camera.models.CameraModel` (its raw image).
            prefilter: paper 001's unfolding prefilter for panoramas (:meth:`prefilter`: the
                footprint of a 7x7 box of camera pixels); fisheye outputs stay raw.
            equalize: histogram equalisation (luminance for colour).
            dtype: ``"uint8"`` or ``"float32"`` (in [0, 1]).

        Returns:
            ``[h, w]`` grey or ``[h, w, 3]`` RGB panorama (row 0 = highest elevation, column 0 =
            forward, azimuth counter-clockwise), or the ``[H, W, 3]`` fisheye image (black
            outside the field of view).
        """
        self.render_cube(data, self._target(fmt, _PAD if prefilter else 0)[0])
        return self._remap(fmt, prefilter, equalize, dtype)

    def render_linear(self, data: mujoco.MjData, fmt: str | PanoramaFormat | CameraModel = "pano288", *,
                      prefilter: bool = False) -> np.ndarray:
        """Linear radiance image of a baked model (``lighting="baked"``): float32, the units of
        :mod:`sim.light.emitters` (a white wall in a lit room ~0.1-1), no clipping up to
        :data:`sim.light.display.L_MAX`. Grey formats are Rec. 709 luminance. Shapes, orientation
        as :meth:`render`; ``prefilter`` averages the radiance itself (a camera averages its
        quantised frame instead: :class:`~sim.render.radiance.PhotometricCapture`)."""
        if not self.baked:
            raise ValueError("render_linear needs a model built with lighting='baked'")
        self.render_cube(data, self._target(fmt, _PAD if prefilter else 0)[0])
        return self._remap_linear(fmt, prefilter)

    def render_many_linear(self, data: mujoco.MjData, formats: list, *,
                           prefilter: bool = False) -> dict[str, np.ndarray]:
        """One cube render, several linear-radiance outputs (see :meth:`render_linear`)."""
        if not self.baked:
            raise ValueError("render_many_linear needs a model built with lighting='baked'")
        self.render_cube(data)
        out = {}
        for fmt in formats:
            key = fmt.name if isinstance(fmt, PanoramaFormat | CameraModel) else str(fmt)
            out[key] = self._remap_linear(fmt, prefilter)
        return out

    def _remap_radiance(self, rmap: RemapMap, channels: int) -> np.ndarray:
        """float32 linear radiance of the last (baked) cube render through ``rmap``: only the
        buffer pixels ``rmap`` reads are decoded (and converted to grey), in place."""
        for rows, cols in self._reads(rmap)[1]:
            lin = self._lin[rows, cols]
            _into(lin, cv2.LUT(self._rgb[rows, cols], DECODE, dst=lin))
            if channels == 1:
                grey = self._lin_grey[rows, cols]
                _into(grey, cv2.cvtColor(lin, cv2.COLOR_RGB2GRAY, dst=grey))
        return rmap.remap(self._lin_grey if channels == 1 else self._lin)

    def _remap_linear(self, fmt: str | PanoramaFormat | CameraModel, prefilter: bool) -> np.ndarray:
        t0 = cv2.getTickCount()
        rmap, pano, channels = self._target(fmt, _PAD if prefilter else 0)
        img = self._remap_radiance(rmap, channels)
        if prefilter and pano:
            img = self.prefilter(img, fmt, _PAD)
        self.timings["remap_ms"] = (cv2.getTickCount() - t0) * 1e3 / cv2.getTickFrequency()
        return np.ascontiguousarray(img, dtype=np.float32)

    def render_many(self, data: mujoco.MjData, formats: list, *, prefilter: bool = False,
                    equalize: bool = False, dtype: str = "uint8") -> dict[str, np.ndarray]:
        """One cube render, several outputs: ``{name: image}`` keyed by format name (a camera
        model's key is its ``name``, e.g. ``"ocam"``)."""
        self.render_cube(data)
        out = {}
        for fmt in formats:
            key = fmt.name if isinstance(fmt, PanoramaFormat | CameraModel) else str(fmt)
            out[key] = self._remap(fmt, prefilter, equalize, dtype)
        return out

    def render_depth(self, data: mujoco.MjData, fmt: str | PanoramaFormat = "pano288") -> np.ndarray:
        """float32 ``[h, w]`` distance from the optical centre along each pixel's ray, metres.

        Nearest-neighbour sampling; 0 where nothing is hit (up to the far plane
        ``vis.map.zfar * stat.extent``) and outside a fisheye's field of view.
        """
        self._current()
        self._draw_faces(data)
        mujoco.mjr_readPixels(None, self._depth, self._full, self._con)
        extent = self.model.stat.extent
        znear = self.model.vis.map.znear * extent
        zfar = self.model.vis.map.zfar * extent
        # This build's offscreen depth is the standard GL window depth (0 = near, 1 = far plane).
        raw = self._depth.astype(np.float64)
        z = znear * zfar / (zfar - raw * (zfar - znear))
        z[raw >= 1.0] = 0.0  # nothing hit
        dist = (z * self._ray_factor).astype(np.float32)
        rmap, _, _ = self._target(fmt, 0)
        return rmap.remap_nearest(dist)

    def render_segmentation(self, data: mujoco.MjData,
                            fmt: str | PanoramaFormat = "pano288") -> np.ndarray:
        """int32 ``[h, w]`` MuJoCo geom id seen by each pixel; -1 = no geom (background, sky).

        Drawn with geom groups 0, 1 and 3: the original primitives, not the merged visual meshes of
        group 2 (:mod:`sim.world.batching`), so ids are those of the model's own geoms."""
        self._current()
        flags = self._scn.flags
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
        groups = self._opt.geomgroup.copy()
        self._opt.geomgroup[:] = [1, 1, 0, 1, 0, 0]
        try:
            self._draw_faces(data)
            mujoco.mjr_readPixels(self._rgb, None, self._full, self._con)
        finally:
            flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = False
            flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = False
            self._opt.geomgroup[:] = groups
        rgb = self._rgb.astype(np.int64)
        seg = rgb[..., 0] + rgb[..., 1] * 256 + rgb[..., 2] * 65536  # segid + 1; 0 = background
        ngeom = self._scn.ngeom
        lut = np.full(ngeom + 2, -1, dtype=np.int32)
        for g in self._scn.geoms[:ngeom]:
            if g.segid >= 0 and g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                lut[g.segid + 1] = g.objid
        seg = lut[np.clip(seg, 0, ngeom + 1)]
        rmap, _, _ = self._target(fmt, 0)
        out = rmap.remap_nearest(seg + 1) - 1  # outside the buffer -> -1
        return out.astype(np.int32)

    def render_exposures(self, data: mujoco.MjData, fmt: str | PanoramaFormat = "pano384",
                         n: int = 5, prefilter: bool = False) -> tuple[list[np.ndarray], np.ndarray]:
        """Exposure series for HDR; see :func:`sim.render.hdr.render_exposure_series`."""
        from sim.render.hdr import render_exposure_series

        return render_exposure_series(self, data, fmt, n, prefilter=prefilter)
