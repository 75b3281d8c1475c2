"""Each layout's importer on a fixture database written in that layout from analytic panoramas."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from layout_fixtures import (
    FMT,
    HORIZON,
    SPACING,
    VERT_RES,
    write_bob,
    write_folder,
    write_moeller,
    write_tiltsearch,
    write_vardy,
)

from sim.capture.verify import dataset_info, verify_dataset
from vpr.data.dataset import open_dataset
from vpr.data.importers import ImportOptions, import_dataset, layout_names
from vpr.data.importers.base import mirror_azimuth
from vpr.evaluation.data import open_images

GEOMETRY = {"vert_res": VERT_RES, "horizon": HORIZON}


def _check_import(out, expected, n_settings=1):
    """Same poses and pixels as written; the files pass ``dataset verify`` and ``dataset info``."""
    ds = open_dataset(out)
    assert len(ds) == len(expected)
    got = {}
    for r in range(len(ds)):
        key = tuple(ds.index[c][r] for c in ("setting", "variant", "ix", "iy", "heading"))
        got[key] = (tuple(float(ds.index[c][r]) for c in ("x", "y", "yaw", "tilt_x", "tilt_y")),
                    ds.image(r))
    assert set(got) == set(expected)
    for key, (pose, img) in expected.items():
        assert got[key][0] == pytest.approx(pose, abs=1e-9), key
        assert np.array_equal(got[key][1], img), key
    rep = verify_dataset(out)
    assert rep.ok, rep.problems
    info = dataset_info(out)
    assert info["images"] == len(expected) and len(info["settings"]) == n_settings
    # the row geometry of the layout (or the command line) is the dataset's format
    fmt = ds.panorama_format(ds.formats[0])
    assert (fmt.width, fmt.height, fmt.channels) == (FMT.width, FMT.height, 1)
    np.testing.assert_allclose(fmt.elevations, (HORIZON - np.arange(FMT.height)) * VERT_RES, atol=1e-10)
    return ds


def test_layout_registry():
    assert layout_names() == ["moeller-db", "vardy", "tiltsearch", "bob-grid", "folder"]
    with pytest.raises(ValueError, match="unknown layout 'nope'; expected one of moeller-db"):
        import_dataset("nope", ".", "out")


def test_moeller_db_mirrors_clockwise_images(tmp_path):
    expected = write_moeller(tmp_path / "src")
    out = tmp_path / "ds"
    res = import_dataset("moeller-db", tmp_path / "src" / "lab_unf.db", out, ImportOptions(spacing=SPACING))
    assert res.images == 12 and res.format == "moeller-db-96x24"
    ds = _check_import(out, expected)
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["settings"]["lab"]["grid"] == {"layout": "square", "spacing": SPACING, "nx": 3, "ny": 2}
    assert meta["settings"]["lab"]["origin"] == [pytest.approx(0.2), pytest.approx(0.5)]
    assert [v["name"] for v in meta["settings"]["lab"]["variants"]] == ["day", "night"]
    assert meta["source"]["layout"] == "moeller-db" and "spec" not in meta
    # column j of the source (clockwise) is column -j of the import; column 0 stays forward
    import cv2

    raw = cv2.imread(str(tmp_path / "src" / "labdayunf" / "cv_3_6_bw3.pgm"), cv2.IMREAD_UNCHANGED)
    img = ds.image(int(ds.select("lab", "day")[4]))  # node (1, 1)
    w = raw.shape[1]
    assert np.array_equal(img[:, 0], raw[:, 0])
    assert np.array_equal(img[:, 10], raw[:, w - 10]) and not np.array_equal(img, raw)
    assert np.array_equal(mirror_azimuth(mirror_azimuth(raw)), raw)
    # --azimuth ccw takes the pixels as they are
    out2 = tmp_path / "ds-ccw"
    import_dataset("moeller-db", tmp_path / "src", out2, ImportOptions(spacing=SPACING, azimuth="ccw"))
    ds2 = open_dataset(out2)
    assert np.array_equal(ds2.image(int(ds2.select("lab", "day")[4])), raw)


def test_vardy_variants_from_sub_folders(tmp_path):
    src = tmp_path / "vardy"
    expected = write_vardy(src, yaw_deg=90.0)
    import_dataset("vardy", src, tmp_path / "ds", ImportOptions(spacing=SPACING, yaw_deg=90.0, **GEOMETRY))
    ds = _check_import(tmp_path / "ds", expected)
    assert [v.name for v in ds.variants("vardy")] == ["arboreal", "original"]
    assert ds.grid("vardy")["nx"] == 3 and ds.grid("vardy")["ny"] == 2


def test_tiltsearch_tilts_become_variants(tmp_path):
    src = tmp_path / "tilts"
    expected = write_tiltsearch(src)
    import_dataset("tiltsearch", src, tmp_path / "ds", ImportOptions(spacing=SPACING))
    ds = _check_import(tmp_path / "ds", expected)
    upright, tilted = ds.variants("tilts")
    assert upright.name == "upright" and upright.upright
    assert tilted.name == "tilt-x5-y0" and tilted.tilt_x_deg == 5.0
    assert "tilt5-constant" in ds.appearance_subsets("tilts")
    assert ds.index["tilt_x"][ds.select("tilts", "tilt-x5-y0")] == pytest.approx(math.radians(5.0))


def test_bob_grid_reads_opencv_yaml_and_spaced_csv(tmp_path):
    src = tmp_path / "antworld"
    expected = write_bob(src)
    # spacing from metadata.grid.separationMM, positions relative to the first node (1.5 m, 2.5 m)
    import_dataset("bob-grid", src, tmp_path / "ds", ImportOptions(**GEOMETRY))
    ds = _check_import(tmp_path / "ds", expected)
    assert ds.grid("antworld")["spacing"] == pytest.approx(SPACING)
    assert ds.metadata["settings"]["antworld"]["origin"] == [pytest.approx(1.5), pytest.approx(2.5)]


def test_folder_of_own_images(tmp_path):
    src = tmp_path / "mine"
    expected = write_folder(src)
    import_dataset("folder", src, tmp_path / "ds", ImportOptions(spacing=SPACING, setting="room", **GEOMETRY))
    ds = _check_import(tmp_path / "ds", expected)
    # rows come out in the generator's order whatever the CSV order
    order = [(ds.index["variant"][r], ds.index["iy"][r], ds.index["ix"][r]) for r in range(len(ds))]
    v_rank = {v.name: k for k, v in enumerate(ds.variants("room"))}
    assert order == sorted(order, key=lambda t: (v_rank[t[0]], t[1], t[2]))


def test_imported_geometry_reaches_the_methods(tmp_path):
    """open_images hands the imported row elevations to MinWarping and the compass."""
    from vpr.evaluation.config import load_experiment
    from vpr.evaluation.methods import build_method

    write_moeller(tmp_path / "src")
    import_dataset("moeller-db", tmp_path / "src", tmp_path / "ds", ImportOptions(spacing=SPACING))
    images = open_images(tmp_path / "ds")
    assert images.fmt.name == "moeller-db-96x24"
    cfg = load_experiment("fleer-pose")
    for mc in cfg.methods[:3]:
        m = build_method(mc, images.fmt)
        np.testing.assert_allclose(m.impl.geometry.fmt.elevations, FMT.elevations, atol=1e-10)
