"""vpr.data.dataset: appearance subsets and variant pairs of the presets (paper 000 definitions),
subsampling, positives, validation errors and the torch adapters.

Subset/pair tests run on the index tables of the presets' plans (no rendering); the adapter tests
use a small dataset written with synthetic images through the real writer.
"""

from __future__ import annotations

import functools
import json
from itertools import permutations
from pathlib import Path

import numpy as np
import pytest
import torch

from sim.capture import writer
from sim.capture.engine import build_metadata
from sim.capture.plan import plan_jobs, plan_table
from sim.capture.spec import load_spec, validate_spec
from vpr.data.dataset import REQUIRED_COLUMNS, GridDataset, open_dataset, subsample_mask
from vpr.data.torch_adapters import NodeClassificationDataset, TripletDataset, to_tensor


@functools.cache
def from_plan(preset: str) -> GridDataset:
    spec = load_spec(preset)
    meta = build_metadata(spec, {s.name: (0.0, 0.0) for s in spec.settings})
    return GridDataset(meta, plan_table(spec), source=f"plan of {preset}")


@pytest.fixture()
def offermann() -> GridDataset:
    return from_plan("offermann")


def test_index_schema_matches_writer() -> None:
    assert REQUIRED_COLUMNS == dict(writer.INDEX_COLUMNS)


def test_splits_follow_table_1(offermann: GridDataset) -> None:
    assert offermann.split("validation") == ["robotics-lab", "robotics-lab-ii"]
    assert offermann.split("test") == ["gantry-lab", "computer-lab-ii"]
    assert len(offermann.split("training")) == 9


def test_subset_counts_of_the_test_settings(offermann: GridDataset) -> None:
    cl2 = {k: len(v) for k, v in offermann.appearance_subsets("computer-lab-ii").items()}
    # 7 upright illuminations -> 7*6 ordered pairs; per tilt angle: 2 illuminations x 4 tilted
    # variants x 2 orders = 16 with constant and 16 with mixed illumination; no rearranged variants.
    assert cl2 == {"illumination": 42, "tilt5-constant": 16, "tilt5-mixed": 16,
                   "tilt10-constant": 16, "tilt10-mixed": 16}
    gl = {k: len(v) for k, v in offermann.appearance_subsets("gantry-lab").items()}
    # 6 upright illuminations; rearranged (open cabinets, clutter; lit like "lights"): constant =
    # ordered pairs among {lights, open-cabinets, clutter} = 6, mixed = 2 x 5 other lights x 2 = 20.
    assert gl == {"illumination": 30, "tilt5-constant": 16, "tilt5-mixed": 16, "tilt10-constant": 16,
                  "tilt10-mixed": 16, "rearranged-constant": 6, "rearranged-mixed": 20}
    assert len(gl) == 7  # paper 000: 7 appearance subsets for the new settings
    small = from_plan("offermann-small").appearance_subsets("gantry-lab")
    assert set(small) == set(gl), "the small preset keeps every appearance subset"
    rl = offermann.appearance_subsets("robotics-lab")
    assert list(rl) == ["illumination"] and len(rl["illumination"]) == 12 * 11  # single subset


def test_subsets_follow_the_definitions_for_every_preset() -> None:
    for preset in ("offermann", "offermann-small", "fleer", "fleer-small"):
        ds = from_plan(preset)
        for s in ds.settings:
            vs = {v.name: v for v in ds.variants(s)}
            subsets = ds.appearance_subsets(s)
            for name, pairs in subsets.items():
                assert pairs, f"{preset}/{s}/{name}: empty subset kept"
                for p in pairs:
                    a, b = vs[p.map], vs[p.query]
                    assert p.map != p.query, "pairs with the same variant twice are excluded"
                    if name == "illumination":
                        assert a.upright and b.upright and not a.rearranged and not b.rearranged
                        assert a.illumination != b.illumination
                    elif name.startswith("tilt"):
                        assert a.upright != b.upright
                        assert not a.rearranged and not b.rearranged
                        angle = max(a.tilt_deg, b.tilt_deg)
                        assert name.startswith(f"tilt{angle:g}-")
                        assert (a.illumination == b.illumination) == name.endswith("constant")
                    else:
                        assert a.upright and b.upright and a.arrangement != b.arrangement
                        assert (a.illumination == b.illumination) == name.endswith("constant")
            plain = [v for v in vs.values() if v.upright and not v.rearranged]
            expected = sum(1 for a, b in permutations(plain, 2) if a.illumination != b.illumination)
            assert len(subsets.get("illumination", [])) == expected
            every = ds.variant_pairs(s)
            assert len(every) == sum(len(p) for p in subsets.values())  # subsets are disjoint


def test_fleer_pairs() -> None:
    ds = from_plan("fleer")
    pairs = ds.variant_pairs("lab")
    assert [(p.map, p.query) for p in pairs] == [("day", "night"), ("night", "day")]
    assert len(ds.variant_pairs("lab", include_same=True)) == 4  # paper 001 also pairs within a db
    m, q = ds.pair_rows(pairs[0], "pano288")
    assert m.size == q.size == 16 * 12 * 4
    pos = ds.positives(q, m)
    assert pos.shape == (768, 768) and (pos.sum(axis=1) == 4).all()  # 4 headings per location
    with pytest.raises(ValueError, match="no appearance subset 'tilt5-mixed'; valid: illumination"):
        ds.variant_pairs("lab", "tilt5-mixed")


@pytest.mark.parametrize(("factor", "rows", "per_row"), [(1, 62, 35), (2, 31, 17), (4, 16, 9), (8, 8, 4)])
def test_triangle_subsampling(offermann: GridDataset, factor: int, rows: int, per_row: int) -> None:
    sel = offermann.select("computer-lab-ii", "lights", "pano384", subsample=factor)
    nodes = offermann.nodes(sel)
    counts = np.unique(nodes[:, 1], return_counts=True)[1]
    assert counts.size == rows and (counts == per_row).all(), "every row holds as many images"
    x, y = offermann.index["x"][sel], offermann.index["y"][sel]
    xy = np.stack([x, y], axis=1)
    d = np.linalg.norm(xy[:, None] - xy[None], axis=2) + np.eye(len(sel)) * 1e9
    np.testing.assert_allclose(d.min(axis=1), 0.05 * factor, rtol=1e-6)  # a triangle grid again
    assert x.min() == 0.0 and y.min() == 0.0


def test_square_subsampling_and_truncation_rule() -> None:
    ix, iy = np.meshgrid(np.arange(7), np.arange(5))
    keep = subsample_mask("square", ix.ravel(), iy.ravel(), 2)
    assert sorted(set(ix.ravel()[keep])) == [0, 2, 4, 6] and sorted(set(iy.ravel()[keep])) == [0, 2, 4]
    ix, iy = np.meshgrid(np.arange(35), np.arange(62))
    keep = subsample_mask("triangle", ix.ravel(), iy.ravel(), 2)
    row0 = sorted(ix.ravel()[keep & (iy.ravel() == 0)])
    assert row0 == list(range(0, 34, 2)), "the column farthest from the origin is dropped"
    with pytest.raises(ValueError, match="factor must be an integer >= 1"):
        subsample_mask("square", ix, iy, 0)


def test_validation_errors_name_file_and_column(tmp_path: Path) -> None:
    spec = validate_spec(SMALL)
    meta = build_metadata(spec, {"lab": (0.0, 0.0), "office": (0.0, 0.0)})
    table = plan_table(spec)
    with pytest.raises(ValueError, match=r"my-index: missing column 'sha256'"):
        GridDataset(meta, {k: v for k, v in table.items() if k != "sha256"}, source="my-index")
    bad = dict(table, ix=table["ix"].astype(object))
    with pytest.raises(ValueError, match=r"my-index: column 'ix': expected int64"):
        GridDataset(meta, bad, source="my-index")
    bad = dict(table, setting=np.array(["attic"] * len(table["ix"]), dtype=object))
    with pytest.raises(ValueError, match=r"column 'setting': values \['attic'\] not in"):
        GridDataset(meta, bad, source="my-index")
    (tmp_path / "metadata.json").write_text(json.dumps(meta))
    (tmp_path / "index.csv").write_text("setting,variant\nlab,day\n")
    with pytest.raises(ValueError, match=rf"{tmp_path}/index.csv: missing column 'ix'"):
        open_dataset(tmp_path)


# ----------------------------------------------------------------------------- on disk + torch
SMALL = {
    "name": "reader", "seed": 1, "formats": ["pano288"],
    "settings": [{"name": "lab", "grid": {"layout": "square", "spacing": 0.2, "nx": 4, "ny": 3},
                  "variants": ["day", "night", {"name": "night-tilt", "scene_variant": "night",
                                                "tilt_x_deg": 5}]},
                 {"name": "office", "split": "training",
                  "grid": {"layout": "triangle", "spacing": 0.1, "nx": 3, "ny": 3},
                  "variants": ["day", "night"]}],
}


@pytest.fixture(scope="module")
def on_disk(tmp_path_factory: pytest.TempPathFactory) -> GridDataset:
    out = tmp_path_factory.mktemp("reader") / "ds"
    spec = validate_spec(SMALL)
    jobs = plan_jobs(spec)
    writer.write_metadata(out, build_metadata(spec, {"lab": (1.0, 1.0), "office": (2.0, 2.0)}))
    for n, job in enumerate(jobs):  # pixel (0, 0) encodes the job number
        img = np.full((48, 288), 7, dtype=np.uint8)
        img[0, 0], img[0, 1] = n % 256, n // 256
        writer.commit_job(out, job, {"pano288": writer.encode_png(img)})
    writer.write_index(out, writer.read_records(out, jobs))
    return open_dataset(out)


def test_open_from_disk_and_csv_fallback(on_disk: GridDataset, tmp_path: Path) -> None:
    assert on_disk.settings == ["lab", "office"] and len(on_disk) == 36 + 18
    row = int(on_disk.select("lab", "night", "pano288")[5])
    img = on_disk.image(row)
    assert img.dtype == np.uint8 and img.shape == (48, 288)
    assert int(img[0, 0]) + 256 * int(img[0, 1]) == row  # one format: row number = job number
    root = on_disk.root
    assert root is not None
    for name in ("metadata.json", "index.csv"):
        (tmp_path / name).write_bytes((root / name).read_bytes())
    csv_only = open_dataset(tmp_path)
    for col in REQUIRED_COLUMNS:
        assert list(csv_only.index[col]) == list(on_disk.index[col]), col


def test_triplet_adapter(on_disk: GridDataset) -> None:
    tri = TripletDataset(on_disk, settings=["lab"], n_negatives=2, seed=3)
    assert len(tri) == 2 * 12  # day and night (upright) queries; the tilted variant is excluded
    idx = on_disk.index
    for i in range(len(tri)):
        q, p, negs = tri.rows(i)
        assert (idx["ix"][q], idx["iy"][q]) == (idx["ix"][p], idx["iy"][p])
        assert idx["variant"][q] != idx["variant"][p]
        for n in negs:
            dist = np.hypot(idx["x"][n] - idx["x"][q], idx["y"][n] - idx["y"][q])
            assert dist > 1.5 * 0.2, "negatives are at least 2 nodes away"
    item = tri[0]
    assert item["query"].shape == (1, 48, 288) and item["query"].dtype == torch.float32
    assert item["negatives"].shape == (2, 1, 48, 288)
    assert tri.rows(4)[1:2] == TripletDataset(on_disk, settings=["lab"], seed=3).rows(4)[1:2]
    tri.set_epoch(1)
    assert len({tuple(tri.rows(i)[2]) for i in range(len(tri))}) > 1


def test_classification_adapter(on_disk: GridDataset) -> None:
    cls = NodeClassificationDataset(on_disk, subsample=1)
    assert cls.num_classes == {"lab": 12, "office": 9}
    assert len(cls) == 36 + 18
    image, label, setting = cls[0]
    assert image.shape == (1, 48, 288) and 0 <= label < 12 and setting == 0
    labels = cls.labels()
    idx = on_disk.index
    rows = [r for r, _, s in cls._items if s == 0]
    for r, lab in zip(rows, labels[: len(rows)], strict=True):
        assert tuple(cls.class_nodes["lab"][lab]) == (idx["ix"][r], idx["iy"][r])
    sub = NodeClassificationDataset(on_disk, settings=["lab"], subsample=2)
    assert sub.num_classes == {"lab": 4}


def test_to_tensor_scales() -> None:
    t = to_tensor(np.full((2, 3, 3), 65535, dtype=np.uint16))
    assert t.shape == (3, 2, 3) and float(t.max()) == 1.0
    with pytest.raises(ValueError, match="uint8 or uint16"):
        to_tensor(np.zeros((2, 2), dtype=np.float32))


def test_reader_checks_shape_and_optionally_sha256(on_disk: GridDataset, tmp_path: Path) -> None:
    """Issue 17: a 10x10 image in a pano288 dataset is an error; ``verify=True`` checks sha256."""
    import shutil

    root = on_disk.root
    assert root is not None
    copy = tmp_path / "ds"
    shutil.copytree(root, copy)
    ds, checked = open_dataset(copy), open_dataset(copy, verify=True)
    row = int(ds.select("lab", "day", "pano288")[0])
    assert checked.image(row).shape == (48, 288)  # intact: the checksum matches
    img = ds.image(row).copy()
    img[10, 10] ^= 1  # same shape, other bytes
    ds.path(row).write_bytes(writer.encode_png(img))
    assert ds.image(row)[10, 10] == img[10, 10]  # verify off: read as stored
    with pytest.raises(ValueError, match="sha256 .* differs from the index"):
        checked.image(row)
    ds.path(row).write_bytes(writer.encode_png(np.zeros((10, 10), np.uint8)))
    with pytest.raises(ValueError, match=r"shape \(10, 10\); expected \(48, 288\) for format 'pano288'"):
        ds.image(row)
    ds.path(row).unlink()
    with pytest.raises(FileNotFoundError, match="image file missing"):
        ds.image(row)
