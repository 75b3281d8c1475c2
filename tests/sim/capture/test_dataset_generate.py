"""Dataset generation: specs and presets, the plan, determinism across workers, SIGKILL + resume,
the Ray engine on a loopback-only local Ray (checked with strace)."""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from importlib import resources
from pathlib import Path

import pytest
import yaml

from sim.capture import writer
from sim.capture.engine import chunk_jobs, generate
from sim.capture.plan import plan_jobs, shift_steps
from sim.capture.spec import load_spec, preset_names, validate_spec

TINY = {
    "name": "tiny", "seed": 7, "formats": ["pano288", "pano384"], "random_shift": True,
    "headings_deg": [0, 90, 180, 270],
    "settings": [{"name": "lab", "grid": {"layout": "triangle", "spacing": 0.15, "nx": 3, "ny": 2},
                  "variants": ["day", "night"]}],
}
N_IMAGES = 2 * 6 * 4 * 2  # variants x nodes x headings x formats


def tree_hashes(root: Path) -> dict[str, str]:
    """sha256 of every file under images/ plus the index files and metadata."""
    out = {}
    for p in sorted((root / "images").rglob("*")):
        if p.is_file():
            out[p.relative_to(root).as_posix()] = hashlib.sha256(p.read_bytes()).hexdigest()
    for name in ("index.parquet", "index.csv", "metadata.json"):
        out[name] = hashlib.sha256((root / name).read_bytes()).hexdigest()
    return out


@pytest.fixture(scope="module")
def tiny_spec(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("spec") / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    return path


@pytest.fixture(scope="module")
def reference(tiny_spec: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    out = tmp_path_factory.mktemp("ref") / "ds"
    result = generate(load_spec(tiny_spec), out, workers=1, progress=False)
    assert (result.images, result.rendered, result.skipped) == (N_IMAGES, N_IMAGES, 0)
    return tree_hashes(out)


# ----------------------------------------------------------------------------- spec and plan
def test_presets_load_and_expand() -> None:
    assert {"offermann", "fleer", "offermann-small", "fleer-small", "fleer-features",
            "fleer-features-hires"} <= set(preset_names())
    fleer = load_spec("fleer")
    assert [s.name for s in fleer.settings] == ["lab", "office"]
    assert fleer.headings_deg == (0.0, 90.0, 180.0, 270.0)
    g = fleer.settings[0].grid
    assert (g.layout, g.nx, g.ny, g.spacing) == ("square", 16, 12, 0.15)
    assert len(plan_jobs(fleer)) == 4 * 768  # 4 databases of 768 images (paper 001)
    for name in ("fleer-features", "fleer-features-hires"):  # a rough-ground day copy, own tilts
        feat = load_spec(name)
        rough = [v for v in feat.settings[0].variants if v.random_tilt_deg]
        assert [(v.name, v.scene_variant, v.random_tilt_deg) for v in rough] == \
            [("day-tilt-random3", "day", 3.0)]
    hires = load_spec("fleer-features-hires")
    assert (hires.camera, hires.face_size) == ("equidistant185-880", 512)
    off = load_spec("offermann")
    splits = {sp: [s.name for s in off.settings if s.split == sp]
              for sp in ("training", "validation", "test")}
    assert splits["validation"] == ["robotics-lab", "robotics-lab-ii"]
    assert splits["test"] == ["gantry-lab", "computer-lab-ii"]
    assert len(splits["training"]) == 9
    cl2 = off.setting("computer-lab-ii")
    assert (cl2.grid.layout, cl2.grid.nx, cl2.grid.ny, cl2.grid.spacing) == ("triangle", 35, 62, 0.05)
    tilted = [v for v in cl2.variants if v.tilt_x_deg or v.tilt_y_deg]
    assert len(tilted) == 16  # 8 tilted images per node for Lights and for No Lights
    assert off.hdr and off.random_shift and off.formats == ("pano384",)


@pytest.mark.parametrize(("patch", "match"), [
    ({"colour": 1}, r"colour: unknown key; valid keys: name, description, seed"),
    ({"formats": ["pano999"]}, r"formats\[0\]: expected one of pano288, pano384"),
    ({"settings": [{"name": "lab", "grid": {"layout": "hex", "spacing": 0.1, "nx": 2, "ny": 2},
                    "variants": ["day"]}]}, r"settings\[0\]\.grid\.layout: expected one of square, triangle"),
    ({"settings": [{"name": "lab", "grid": "nope", "variants": ["day"]}]},
     r"settings\[0\]\.grid: unknown grid"),
    ({"settings": [{"name": "lab", "grid": {"layout": "square", "spacing": 0.1, "nx": 2, "ny": 2},
                    "variants": [{"name": "day", "tilt": 3}]}]},
     r"settings\[0\]\.variants\[0\]\.tilt: unknown key; valid keys: name, scene_variant"),
    ({"settings": [{"name": "lab", "grid": {"layout": "square", "spacing": 0.1, "nx": 2, "ny": 2},
                    "variants": [{"name": "day", "tilt_x_deg": 30}]}]},
     r"variants\[0\]\.tilt_x_deg: expected a number in \[-15, 15\], got 30"),
])
def test_spec_errors_name_file_and_key(patch: dict, match: str) -> None:
    with pytest.raises(ValueError, match=r"^my\.yaml: ") as info:
        validate_spec({**TINY, **patch}, "my.yaml")
    assert re.search(match, str(info.value)), str(info.value)


def test_presets_name_existing_scene_variants() -> None:
    """Every variant of every shipped dataset preset is a variant its scene has (checked here
    rather than after the bakes of a generation run), and settings-day-night covers every shipped
    setting with its three illuminations."""
    from sim.world.spec import load_spec as load_scene_spec

    scenes: dict[str, set[str]] = {}
    for preset in preset_names():
        for s in load_spec(preset).settings:
            have = scenes.setdefault(s.scene, set(load_scene_spec(s.scene).variants))
            for v in s.variants:
                assert v.scene_variant in have, (preset, s.name, v.name, v.scene_variant)
    sdn = load_spec("settings-day-night")
    shipped = sorted(f.name[:-5].replace("_", "-") for f in resources.files("scenes").iterdir()
                     if f.name.endswith(".yaml") and f.name != "variants.yaml")
    assert sorted(s.name for s in sdn.settings) == shipped
    for s in sdn.settings:
        assert {v.name for v in s.variants} == {"day", "night", "lights"}
        assert {v.illumination for v in s.variants} == {"day", "night", "lights"}


def test_unknown_preset_lists_valid_ones() -> None:
    with pytest.raises(ValueError, match="fleer-small"):
        load_spec("no-such-preset")


def test_plan_is_order_independent() -> None:
    """Per-job RNG: a job's random shift does not depend on the other jobs in the plan."""
    spec = validate_spec(TINY)
    jobs = plan_jobs(spec)
    assert len(jobs) == N_IMAGES // 2 and shift_steps(spec) == 96  # gcd(288, 384)
    assert len({j.shift for j in jobs}) > 10
    two = {**TINY, "settings": [{**TINY["settings"][0], "name": "office"}, TINY["settings"][0]]}
    other = {j.key: j for j in plan_jobs(validate_spec(two))}
    assert all(other[j.key] == j for j in jobs)
    chunks = chunk_jobs(jobs, 5)
    assert [j for c in chunks for j in c] == jobs
    assert all(len({(j.setting, j.variant) for j in c}) == 1 and len(c) <= 5 for c in chunks)


# ----------------------------------------------------------------------------- generation
@pytest.mark.slow
def test_one_and_two_workers_identical(tiny_spec: Path, reference: dict[str, str], tmp_path: Path) -> None:
    result = generate(load_spec(tiny_spec), tmp_path / "ds", workers=2, progress=False)
    assert result.engine == "process pool" and result.images_per_s > 0
    assert tree_hashes(tmp_path / "ds") == reference
    again = generate(load_spec(tiny_spec), tmp_path / "ds", workers=2, progress=False)
    assert (again.rendered, again.skipped) == (0, N_IMAGES)


def _cli(spec: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "sim.capture", "generate", str(spec), "--out", str(out),
            "--no-progress", *extra]


@pytest.mark.slow
def test_sigkill_midway_then_resume(tiny_spec: Path, reference: dict[str, str], tmp_path: Path) -> None:
    out = tmp_path / "ds"
    proc = subprocess.Popen(_cli(tiny_spec, out), start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    records = []
    while time.monotonic() < deadline and proc.poll() is None:
        records = list((out / "records").rglob("*.json")) if (out / "records").is_dir() else []
        if len(records) >= 3:
            break
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "generation finished before it could be killed"
    assert 3 <= len(records) < N_IMAGES // 2
    assert not (out / "index.parquet").exists()
    # Finished files must survive the rerun untouched (same inode and mtime).
    done = {p: (p.stat().st_ino, p.stat().st_mtime_ns)
            for p in (out / "images").rglob("*.png") if not p.name.startswith(".")}
    rerun = subprocess.run(_cli(tiny_spec, out, "--json"), capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    summary = json.loads(rerun.stdout)
    assert summary["skipped"] >= 2 * 3 and summary["images"] == N_IMAGES
    assert tree_hashes(out) == reference
    assert not [p for p in out.rglob(".*") if p.is_file()], "temporary files left behind"
    for p, stamp in done.items():
        assert (p.stat().st_ino, p.stat().st_mtime_ns) == stamp, f"{p} was rewritten"


# ----------------------------------------------------------------------------- Ray
_RAY_SCRIPT = """
import json, sys
from pathlib import Path
from sim.capture.ray_engine import start_local_ray   # must come before any `import ray`
from sim.capture.engine import generate
from sim.capture.spec import load_spec
run = Path(sys.argv[1])
address = start_local_ray(run, num_cpus=2)
result = generate(load_spec(sys.argv[2]), run / "out", workers=2, ray_address=address, progress=False)
import ray
ray.shutdown()
print(json.dumps({"address": address, **result.__dict__}))
"""
_LOOPBACK = re.compile(r'inet_addr\("127\.\d+\.\d+\.\d+"\)|inet_pton\(AF_INET6, "(::1|::ffff:127\.[\d.]+)"')


@pytest.fixture(scope="module")
def ray_run(tiny_spec: Path) -> dict:
    if importlib.util.find_spec("ray") is None:
        pytest.skip("ray is not installed: pip install 'ray==2.60.*'")
    run = Path(tempfile.mkdtemp(prefix="pnray", dir="/tmp"))  # short: Ray's socket paths <= 107 bytes
    (run / "run.py").write_text(_RAY_SCRIPT)
    strace = shutil.which("strace")
    cmd = [sys.executable, str(run / "run.py"), str(run), str(tiny_spec)]
    if strace:
        cmd = [strace, "-f", "-qq", "--seccomp-bpf", "-e", "trace=connect",
               "-o", str(run / "connect.log"), *cmd]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=420)
    assert proc.returncode == 0, proc.stderr[-3000:]
    yield {"run": run, "result": json.loads(proc.stdout.strip().splitlines()[-1]), "strace": strace}
    shutil.rmtree(run, ignore_errors=True)


@pytest.mark.slow
def test_ray_engine_matches_local(ray_run: dict, reference: dict[str, str]) -> None:
    assert ray_run["result"]["engine"] == "ray"
    assert ray_run["result"]["address"].startswith("127.0.0.1:")
    assert tree_hashes(ray_run["run"] / "out") == reference


@pytest.mark.slow
def test_local_ray_connects_only_to_loopback(ray_run: dict) -> None:
    if not ray_run["strace"]:
        pytest.skip("strace is not installed (apt-get install -y strace)")
    lines = (ray_run["run"] / "connect.log").read_text().splitlines()
    inet = [ln for ln in lines if "connect(" in ln and ("AF_INET" in ln)]
    assert inet, "strace saw no TCP connect at all: is the trace working?"
    bad = [ln for ln in inet if not _LOOPBACK.search(ln)]
    assert not bad, "non-loopback connect():\n" + "\n".join(bad[:10])


def test_writer_atomic_write_leaves_no_temp(tmp_path: Path) -> None:
    writer.atomic_write_bytes(tmp_path / "a" / "x.bin", b"abc")
    assert (tmp_path / "a" / "x.bin").read_bytes() == b"abc"
    assert [p.name for p in (tmp_path / "a").iterdir()] == ["x.bin"]
    (tmp_path / "a" / ".x.bin.tmp-123").write_bytes(b"partial")
    assert writer.remove_stale_temp(tmp_path) == 0  # only images/ and records/ and top level
    (tmp_path / ".index.csv.tmp-9").write_bytes(b"partial")
    assert writer.remove_stale_temp(tmp_path) == 1


@pytest.mark.parametrize(("setting", "match"), [
    ({"name": "attic", "grid": {"layout": "square", "spacing": 0.2, "nx": 2, "ny": 2}, "variants": ["day"]},
     r"^bad\.yaml: settings\[0\]\.scene: unknown scene 'attic'"),
    ({"name": "lab", "grid": {"layout": "square", "spacing": 0.2, "nx": 2, "ny": 2}, "variants": ["disco"]},
     r"^bad\.yaml: settings\[0\] \(lab\): variant 'disco': scene_variant: unknown variant 'disco'"),
    ({"name": "lab", "grid": {"layout": "square", "spacing": 0.5, "nx": 30, "ny": 2}, "variants": ["day"]},
     r"^bad\.yaml: settings\[0\]\.grid: setting 'lab': \d+ of 60 grid nodes are not free"),
])
def test_scene_problems_name_the_spec_key(setting: dict, match: str, tmp_path: Path) -> None:
    spec = validate_spec({**TINY, "settings": [setting]}, "bad.yaml")
    with pytest.raises(ValueError, match=match):
        generate(spec, tmp_path / "ds", progress=False)
    assert not (tmp_path / "ds").exists()  # issue 17: a failed run leaves no empty --out folder
    (tmp_path / "mine").mkdir()  # a folder the user made stays
    with pytest.raises(ValueError, match=match):
        generate(spec, tmp_path / "mine", progress=False)
    assert (tmp_path / "mine").is_dir()


@pytest.mark.parametrize(("address", "match"), [
    ("256.1.1.1:9", "cannot connect"), ("127.0.0.1:9", "cannot connect"),
    ("nonsense", "expected 'local', 'auto' or"), ("host:99999", "expected .* port in 1..65535"),
])
def test_unreachable_ray_address_fails_fast(address: str, match: str, tmp_path: Path) -> None:
    """Issue 17: ``--ray 256.1.1.1:9`` ran past 240 s; now a TCP check with a timeout comes first."""
    t0 = time.monotonic()
    with pytest.raises(ValueError, match=f"--ray '{re.escape(address)}': {match}"):
        generate(validate_spec(TINY), tmp_path / "ds", ray_address=address, progress=False)
    assert time.monotonic() - t0 < 60  # a bound on a hang, not a speed figure
    assert not (tmp_path / "ds").exists()


def _session_pids(sid: int) -> list[int]:
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":
            pids.append(int(stat.parent.name))
    return pids


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux only")
def test_workers_die_quietly_with_a_killed_parent(tiny_spec: Path, tmp_path: Path) -> None:
    """Issue 17: SIGKILL of ``dataset generate --workers 2`` left orphaned workers printing
    BrokenPipeError tracebacks; they now end with their parent, and print nothing."""
    out, log = tmp_path / "ds", tmp_path / "stderr.txt"
    with open(log, "wb") as err:
        proc = subprocess.Popen(_cli(tiny_spec, out, "--workers", "2"), start_new_session=True,
                                stdout=subprocess.DEVNULL, stderr=err)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        if (out / "records").is_dir() and any((out / "records").rglob("*.json")):
            break
        time.sleep(0.01)
    assert proc.poll() is None, "generation finished before it could be killed"
    assert len(_session_pids(proc.pid)) >= 3  # the parent and its two workers
    os.kill(proc.pid, signal.SIGKILL)  # the parent only
    proc.wait()
    deadline = time.monotonic() + 30
    while _session_pids(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    left = _session_pids(proc.pid)
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, f"orphaned workers {left}"
    time.sleep(0.2)
    assert "Traceback" not in log.read_text(errors="replace")


def test_refuses_foreign_or_orphaned_folders(tmp_path: Path) -> None:
    spec = validate_spec(TINY)
    (tmp_path / "a" / "records").mkdir(parents=True)
    with pytest.raises(ValueError, match="no metadata.json"):
        generate(spec, tmp_path / "a", progress=False)
    (tmp_path / "b").mkdir()
    writer.write_metadata(tmp_path / "b", {"format": writer.FORMAT_NAME, "spec": {}, "name": "x", "seed": 1})
    with pytest.raises(ValueError, match="holds a dataset of another spec"):
        generate(spec, tmp_path / "b", progress=False)
