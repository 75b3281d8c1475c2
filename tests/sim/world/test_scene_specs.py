"""Scene specs: every shipped spec validates and compiles; bad specs name the file and the key."""

from __future__ import annotations

from pathlib import Path

import mujoco
import pytest
import yaml

import scenes
from sim.world.builder import build_scene
from sim.world.lighting import MAX_ACTIVE_LIGHTS
from sim.world.spec import load_spec

SETTINGS = [
    "Computer Lab",
    "Uni Office",
    "Blank Living Room",
    "Blank Storage Room",
    "Home Office",
    "Large Living Room",
    "Long Hallway",
    "Small Living Room",
    "Short Hallway",
    "Robotics Lab",
    "Gantry Lab",
    "Computer Lab II",
    "Robotics Lab II",
    "Lab",
    "Office",
]


def test_all_fifteen_settings_are_shipped() -> None:
    titles = {load_spec(n)["title"] for n in scenes.scene_names()}
    assert titles == set(SETTINGS)
    for path in scenes.spec_files():
        assert load_spec(path).name == path.stem.replace("_", "-")


@pytest.mark.parametrize("name", scenes.scene_names())
def test_spec_compiles_with_light_budget(name: str) -> None:
    scene = build_scene(name, lighting="classic")  # MuJoCo's light budget (baked uses none)
    assert isinstance(scene.model, mujoco.MjModel)
    assert len(scene.variants) >= 8
    assert len(scene.camera_names) == 5
    for v in scene.variants:
        if v in scene.rebuild_variants:
            continue
        scene.apply_variant(scene.model, v)
        active = int(scene.model.light_active.sum()) + int(scene.model.vis.headlight.active)
        assert active <= MAX_ACTIVE_LIGHTS, (name, v, active)
    x, y, _ = scene.default_pose
    assert scene.is_free(x, y, 0.1)


def test_variant_kinds_cover_the_design() -> None:
    kinds = set()
    for n in scenes.scene_names():
        kinds |= set(load_spec(n).variants)
    illumination = {
        "lights-on",
        "lights-off",
        "lights-near",
        "lights-far",
        "sunny",
        "cloudy",
        "rainy",
        "morning",
        "shutters",
        "curtains",
        "projector",
        "point-lights",
        "night",
    }
    assert illumination <= kinds
    assert {"chairs-moved", "cabinets-open", "clutter-added", "ramp", "threshold", "carpet", "bump"} <= kinds


def _write(tmp_path: Path, mutate) -> Path:
    raw = yaml.safe_load(scenes.spec_path("uni-office").read_text())
    mutate(raw)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.mark.parametrize(
    ("mutate", "key", "expect"),
    [
        (lambda r: r.update(colour=1), "colour", "unknown key; valid keys"),
        (lambda r: r["room"].update(size="big"), "room.size", "expected a list of 2 numbers"),
        (lambda r: r["furniture"][3].update(pose=[1, 2]), "furniture[3].pose", "list of 3 numbers"),
        (lambda r: r["furniture"][0].update(type="piano"), "furniture[0].type", "expected one of"),
        (lambda r: r["furniture"][0]["params"].update(legs=3), "furniture[0].params.legs", "valid:"),
        (lambda r: r["windows"][0].update(wall="up"), "windows[0].wall", "south, north, west, east"),
        (lambda r: r["variants"].append("disco"), "variants[", "unknown shared variant"),
        (
            lambda r: r["variants"].append({"name": "x", "ceiling": "half"}),
            "variants[",
            "all, none, near, far",
        ),
        (lambda r: r.pop("room"), "room", "missing required key"),
        (lambda r: r["clutter"].update(count=1.5), "clutter.count", "an integer"),
        (lambda r: r["furniture"][1].update(pose=[9, 1, 0]), "furniture[1].pose", "inside the room"),
        (lambda r: r["doors"][0].update(offset=30), "doors[0].offset", "inside the south wall"),
    ],
)
def test_bad_spec_names_file_and_key(tmp_path: Path, mutate, key: str, expect: str) -> None:
    path = _write(tmp_path, mutate)
    with pytest.raises(ValueError) as info:
        load_spec(path)
    msg = str(info.value)
    assert str(path) in msg and key in msg and expect in msg, msg


def test_missing_file_and_malformed_yaml(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="not found"):
        load_spec(tmp_path / "nope.yaml")
    bad = tmp_path / "broken.yaml"
    bad.write_text("name: [unclosed\nroom: {size: [1, 2]\n")
    with pytest.raises(ValueError, match=r"broken\.yaml: malformed YAML"):
        load_spec(bad)
    with pytest.raises(ValueError, match="unknown scene 'no-such-room'; valid: "):
        load_spec("no-such-room")


def test_user_scene_without_code(tmp_path: Path) -> None:
    path = tmp_path / "my_room.yaml"
    path.write_text(
        "name: my-room\ntitle: My Room\nroom: {size: [4, 3]}\n"
        "windows: [{wall: north, offset: 2}]\nlights: {ceiling: [[2, 1.5]]}\n"
        "furniture:\n  - {type: sofa, pose: [2, 2.5, 0]}\n  - {type: cabinet, pose: [0.5, 0.3, 180]}\n"
        "clutter: {count: 2, extra: 2, seed: 1}\nvariants: [lights-on, night, cabinets-open, clutter-added]\n"
    )
    scene = build_scene(path)
    assert scene.name == "my-room" and scene.variants[1] == "night"
    assert scene.extent == (0.0, 4.0, 0.0, 3.0)


@pytest.mark.parametrize(("patch", "match"), [
    (lambda r: r["clutter"].update(count=100_000_000), r"clutter\.count: expected an integer in \[0, 200\]"),
    (lambda r: r["room"].update(size=[100_000.0, 100_000.0]),
     r"room\.size\[0\]: expected a number in \[1, 50\]"),
    (lambda r: r["furniture"].append({"type": "cabinet", "pose": [1, 1, 0],
                                      "params": {"size": [-1, 0.4, 1.9]}}),
     r"furniture\[\d+\]\.params\.size: expected lengths in \(0, 20\] m"),
    (lambda r: r["furniture"].append({"type": "cabinet", "pose": [1, 1, 0], "params": {"shelves": 10**9}}),
     r"furniture\[\d+\]\.params\.shelves: expected an integer in \[0, 200\]"),
    (lambda r: r["room"].update(height=float("nan")),
     r"room\.height: expected a number in \[1, 10\], got nan"),
])
def test_out_of_range_values_name_the_key_before_mujoco(patch, match, tmp_path):
    """Issue 17: no hang on a huge clutter count, no black 100 km room, no MuJoCo
    ``Element name ''`` error for a negative size: the spec check names the key path."""
    import copy

    from sim.world.spec import load_spec

    raw = copy.deepcopy(yaml.safe_load(scenes.spec_path("computer-lab").read_text()))
    patch(raw)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ValueError, match=f"bad.yaml: {match}"):
        load_spec(path)
