"""Worker side of dataset generation: scenes, grid origins and rendering one job to PNG bytes.

A :class:`JobRenderer` lives in one worker process (pool worker or Ray worker). It builds the
scene and the :class:`~sim.render.renderer.PanoramaRenderer` of a setting the first time a job of
that setting arrives and keeps the most recent ones, so a worker builds each scene once per
setting. Everything a job's images depend on is in the job and the spec (scene seed, variant,
pose), never in the worker's history: ``Scene.apply_variant`` starts from the base state.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from typing import Any

import numpy as np

from sim.capture.plan import CaptureJob, grid_positions, grid_size
from sim.capture.spec import DatasetSpec, SettingSpec
from sim.capture.writer import encode_png

__all__ = ["JobRenderer", "resolve_origin", "resolve_origins", "job_seed", "uses_camera_model"]

_CACHE = 2  # scenes kept per worker


def _build(setting: SettingSpec, spec: DatasetSpec, variant: str | None = None,
           geometry_only: bool = False) -> Any:
    """The scene of ``setting`` as the spec renders it; ``geometry_only``: for poses and
    variant names only (classic lighting, nothing merged or baked)."""
    from sim.world.builder import build_scene

    kwargs: dict[str, Any] = {"face_size": spec.face_size}
    if variant is not None:
        kwargs["variant"] = variant
    if geometry_only:
        kwargs.update(lighting="classic", batch_static=False)
    elif spec.lighting is not None:
        kwargs["lighting"] = spec.lighting
    return build_scene(setting.scene, spec.scene_seed, **kwargs)


def job_seed(spec: DatasetSpec, job: CaptureJob, fmt: str) -> int:
    """Seed of a job's camera noise in format ``fmt`` (64-bit BLAKE2b of seed, job key, format):
    independent of job order and worker count."""
    key = f"{spec.seed}|{job.key}|{fmt}".encode()
    return int.from_bytes(hashlib.blake2b(key, digest_size=8, person=b"panonav-noise").digest(), "little")


def resolve_origin(setting: SettingSpec, scene: Any, clearance: float) -> tuple[float, float]:
    """World (x, y) of grid node (0, 0) for ``setting`` in ``scene``; checks every node is free.

    ``origin: center`` centres the grid on the scene's ``capture_area`` (or its default pose).

    Raises:
        ValueError: a node lies outside the room or within ``clearance`` metres of furniture.
    """
    g = setting.grid
    if g.origin == "center":
        area = scene.spec.data.get("capture_area")
        if area is not None:
            cx, cy = (area[0] + area[1]) / 2.0, (area[2] + area[3]) / 2.0
        else:
            cx, cy = scene.default_pose[0], scene.default_pose[1]
        w, h = grid_size(g)
        origin = (round(cx - w / 2.0, 6), round(cy - h / 2.0, 6))
    else:
        origin = (float(g.origin[0]), float(g.origin[1]))
    ix, iy, x, y = grid_positions(g)
    blocked = [(int(a), int(b)) for a, b, px, py in zip(ix, iy, x, y, strict=True)
               if not scene.is_free(origin[0] + px, origin[1] + py, clearance)]
    if blocked:
        w, h = grid_size(g)
        raise ValueError(
            f"setting {setting.name!r}: {len(blocked)} of {ix.size} grid nodes are not free in scene "
            f"{setting.scene!r} (clearance {clearance} m), first {blocked[:3]}; the grid spans "
            f"{w:.2f} x {h:.2f} m from origin {origin} (scene extent {scene.extent}, capture_area "
            f"{scene.spec.data.get('capture_area')}); move it (grid origin) or shrink it")
    return origin


def resolve_origins(spec: DatasetSpec) -> dict[str, tuple[float, float]]:
    """:func:`resolve_origin` for every setting (builds each scene once, no renderer)."""
    out = {}
    for i, s in enumerate(spec.settings):
        try:
            scene = _build(s, spec, geometry_only=True)
        except ValueError as err:
            raise ValueError(f"{spec.source}: settings[{i}].scene: {err}") from None
        for v in s.variants:
            try:
                scene.variant_spec(v.scene_variant)  # unknown scene variants fail early
            except ValueError as err:
                raise ValueError(f"{spec.source}: settings[{i}] ({s.name}): variant {v.name!r}: "
                                 f"scene_variant: {err}") from None
        try:
            out[s.name] = resolve_origin(s, scene, spec.clearance)
        except ValueError as err:
            raise ValueError(f"{spec.source}: settings[{i}].grid: {err}") from None
    return out


def uses_camera_model(spec: DatasetSpec, renderer: Any) -> bool:
    """Images go through the photometric camera model when the spec has a ``photometric``
    section or the renderer yields linear radiance (baked lighting; then the default preset)."""
    from sim.render.radiance import yields_radiance

    return spec.photometric is not None or yields_radiance(renderer)


class _Setting:
    """A built scene with its renderer and simulation state."""

    def __init__(self, setting: SettingSpec, spec: DatasetSpec, rebuild_variant: str | None) -> None:
        import mujoco

        from sim.camera.config import load_camera
        from sim.render.renderer import PanoramaRenderer

        self.scene = _build(setting, spec, rebuild_variant)
        self.data = mujoco.MjData(self.scene.model)
        camera = load_camera(spec.camera)
        self.renderer = PanoramaRenderer(self.scene.model, list(self.scene.camera_names),
                                         camera=camera, face_size=spec.face_size)
        self.variant: str | None = None
        self.capture = None
        if uses_camera_model(spec, self.renderer):
            from sim.camera.photometric import photometric_preset
            from sim.render.radiance import PhotometricCapture

            params = spec.photometric_params() or photometric_preset()
            self.capture = PhotometricCapture(params, fisheye=camera, prefilter=spec.prefilter,
                                              renderer=self.renderer)

    def close(self) -> None:
        self.renderer.close()


class JobRenderer:
    """Render capture jobs of one spec into PNG bytes (one instance per worker process).

    Args:
        spec: the dataset spec.
        origins: world (x, y) of node (0, 0) per setting (from :func:`resolve_origins`).
    """

    def __init__(self, spec: DatasetSpec, origins: dict[str, tuple[float, float]]) -> None:
        self.spec = spec
        self.origins = {k: (float(v[0]), float(v[1])) for k, v in origins.items()}
        self._settings: OrderedDict[tuple[str, str | None], _Setting] = OrderedDict()
        self.scenes_built = 0

    def _get(self, job: CaptureJob) -> _Setting:
        setting = self.spec.setting(job.setting)
        rebuild = None
        key = (job.setting, None)
        if key not in self._settings:
            self._settings[key] = _Setting(setting, self.spec, None)
            self.scenes_built += 1
        entry = self._settings[key]
        if job.scene_variant in entry.scene.rebuild_variants:  # ground features: own build
            rebuild = job.scene_variant
            key = (job.setting, rebuild)
            if key not in self._settings:
                self._settings[key] = _Setting(setting, self.spec, rebuild)
                self.scenes_built += 1
            entry = self._settings[key]
        self._settings.move_to_end(key)
        while len(self._settings) > _CACHE:
            _, old = self._settings.popitem(last=False)
            old.close()
        return entry

    def render(self, job: CaptureJob) -> dict[str, np.ndarray]:
        """Images of ``job``: ``{format: uint8 (uint16 with HDR) [h, w] or [h, w, 3]}``."""
        s = self._get(job)
        if s.variant != job.scene_variant:
            s.scene.apply_variant(s.scene.model, job.scene_variant)
            s.variant = job.scene_variant
        if s.capture is not None:
            return self._camera_images(s, job)
        ox, oy = self.origins[job.setting]
        s.scene.set_rig_pose(s.data, ox + job.x, oy + job.y, job.yaw, job.tilt_x, job.tilt_y)
        if not self.spec.hdr:
            return s.renderer.render_many(s.data, list(self.spec.formats), prefilter=self.spec.prefilter)
        from sim.render.hdr import hdr_image

        out = {}
        for fmt in self.spec.formats:
            images, times = s.renderer.render_exposures(s.data, fmt, self.spec.hdr_exposures,
                                                        prefilter=self.spec.prefilter)
            out[fmt] = hdr_image(images, times, bits=16, tonemap=self.spec.hdr_tonemap)
        return out

    def _camera_images(self, s: _Setting, job: CaptureJob) -> dict[str, np.ndarray]:
        """Radiance -> photometric camera per format (HDR: a bracket, fused). In ``"variant"``
        exposure mode each (setting, illumination, format), in ``"setting"`` mode each (setting,
        format), is metered once on the reference view of its metering variant
        (:meth:`SettingSpec.metering_variant`): the grid's centre, heading 0, untilted, default
        arrangement (the same view whatever the job order)."""
        from sim.render.radiance import render_radiance

        cap, spec = s.capture, self.spec
        ox, oy = self.origins[job.setting]
        setting = spec.setting(job.setting)
        per = "setting" if cap.params.exposure_mode == "setting" else "illumination"
        meter = setting.metering_variant(job.variant, per)
        rebuilt = s.scene.rebuild_variants
        if meter.scene_variant != job.scene_variant and (meter.scene_variant in rebuilt
                                                         or job.scene_variant in rebuilt):
            meter = setting.variant(job.variant)  # the metering view would need another build
        keys = {fmt: (job.setting, meter.name, fmt) for fmt in spec.formats}
        if any(cap.needs_reference(k) for k in keys.values()):
            if meter.scene_variant != s.variant:
                s.scene.apply_variant(s.scene.model, meter.scene_variant)
            w, h = grid_size(setting.grid)
            s.scene.set_rig_pose(s.data, ox + w / 2.0, oy + h / 2.0, 0.0, 0.0, 0.0)
            for fmt, key in keys.items():
                if cap.needs_reference(key):
                    cap.meter(key, fmt, render_radiance(s.renderer, s.data, fmt))
            if meter.scene_variant != s.variant:
                s.scene.apply_variant(s.scene.model, job.scene_variant)
        s.scene.set_rig_pose(s.data, ox + job.x, oy + job.y, job.yaw, job.tilt_x, job.tilt_y)
        out = {}
        for fmt in spec.formats:
            key = keys[fmt]
            rad = render_radiance(s.renderer, s.data, fmt)  # unfiltered: the camera filters its frames
            seed = job_seed(spec, job, fmt)
            if spec.hdr:
                out[fmt] = cap.hdr(rad, fmt, seed, spec.hdr_exposures, key, tonemap=spec.hdr_tonemap)
            else:
                img = cap.frame(rad, fmt, seed, key)
                # 12-bit codes go into the high bits of a 16-bit PNG (the PNG sBIT convention).
                out[fmt] = img if img.dtype == np.uint8 else (img << 4) | (img >> 8)
        return out

    def render_png(self, job: CaptureJob) -> dict[str, bytes]:
        """:meth:`render` encoded as PNG bytes, ``{format: bytes}`` in spec format order."""
        return {fmt: encode_png(img) for fmt, img in self.render(job).items()}

    def close(self) -> None:
        """Free every renderer (idempotent)."""
        while self._settings:
            _, s = self._settings.popitem()
            s.close()
