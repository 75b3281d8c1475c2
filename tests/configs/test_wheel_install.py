"""A non-editable wheel, installed into a fresh venv and run outside the source tree, finds every
preset and scene (package data read with importlib.resources) and runs the issue-10 commands:
``panonav dataset generate fleer-small`` and ``panonav evaluate`` of the ``fleer-pose`` experiment
(its methods and protocol, with sample sizes cut so the test stays short)."""

from __future__ import annotations

import os
import subprocess
import sys
import venv
from pathlib import Path

import numpy
import pytest
import yaml

import configs

REPO = Path(__file__).resolve().parents[2]

CHECK = r"""
import sys
from pathlib import Path

import agents, configs, scenes, sim, vpr
root = Path(sys.argv[1]).resolve()
for mod in (agents, configs, scenes, sim, vpr):
    assert root not in Path(mod.__file__).resolve().parents, f"{mod.__name__} from the source tree"
    assert "site-packages" in mod.__file__, mod.__file__

from sim.camera.config import camera_names, load_camera
from sim.capture.spec import load_spec as load_dataset, preset_names as dataset_names
from sim.envs.config import load_config as load_env, preset_names as env_names
from sim.world.spec import load_spec as load_scene
from vpr.evaluation.config import REFERENCE_FILE, experiment_names, load_experiment
from vpr.learning.runs import load_config as load_training, preset_names as training_names

counts = {}
counts["scenes"] = [load_scene(n).name for n in scenes.scene_names()]
counts["cameras"] = [type(load_camera(n)).__name__ for n in camera_names()]
counts["datasets"] = [load_dataset(n).name for n in dataset_names()]
counts["envs"] = [type(load_env(n)).__name__ for n in env_names()]
counts["experiments"] = [load_experiment(n).name for n in experiment_names()]
for kind in ("hybrid", "retrieval"):
    counts["training-" + kind] = [load_training(n, kind)["name"] for n in training_names(kind)]
assert REFERENCE_FILE.is_file()
for kind in configs.KINDS:
    assert configs.preset_names(kind), kind
print({k: len(v) for k, v in counts.items()})
"""


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float) -> str:
    res = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert res.returncode == 0, f"{cmd} failed ({res.returncode}):\n{res.stdout}\n{res.stderr}"
    return res.stdout


def _source_tree_counts() -> dict[str, int]:
    """What CHECK prints, counted here from the source tree (editable install)."""
    import scenes
    from sim.camera.config import camera_names
    from sim.capture.spec import preset_names as dataset_names
    from sim.envs.config import preset_names as env_names
    from vpr.evaluation.config import experiment_names
    from vpr.learning.runs import preset_names as training_names

    return {"scenes": len(scenes.scene_names()), "cameras": len(camera_names()),
            "datasets": len(dataset_names()), "envs": len(env_names()),
            "experiments": len(experiment_names()),
            "training-hybrid": len(training_names("hybrid")),
            "training-retrieval": len(training_names("retrieval"))}


@pytest.mark.slow
def test_wheel_install_outside_the_source_tree(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.update(LP_NUM_THREADS="1", OMP_NUM_THREADS="1")
    wheels = tmp_path / "wheels"
    _run([sys.executable, "-m", "pip", "wheel", str(REPO), "--no-deps", "--no-build-isolation", "-q",
          "-w", str(wheels)], REPO, env, 600)
    (wheel,) = wheels.glob("panonav-*.whl")
    prefix = tmp_path / "venv"
    venv.create(prefix, with_pip=False)
    py = prefix / "bin" / "python"
    site = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                     tmp_path, env, 60).strip())
    # the main venv's packages (numpy, mujoco, torch, ...) behind the wheel's own site-packages
    (site / "zz_main_venv.pth").write_text(str(Path(numpy.__file__).resolve().parents[1]) + "\n")
    _run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)], tmp_path, env, 300)
    work = tmp_path / "elsewhere"
    work.mkdir()
    counts = _run([str(py), "-c", CHECK, str(REPO)], work, env, 300)
    assert counts.strip() == str(_source_tree_counts()), counts  # every preset the source tree has
    panonav = str(prefix / "bin" / "panonav")
    _run([panonav, "dataset", "generate", "fleer-small", "--out", "ds", "--workers", "2"], work, env, 600)
    assert (work / "ds" / "metadata.json").is_file()
    experiment = yaml.safe_load(configs.preset_path("experiments", "fleer-pose").read_text())
    experiment["pose"].update(same_pairs=40, cross_pairs=40, runtime_pairs=4, min_bin_count=2)
    (work / "fleer-pose.yaml").write_text(yaml.safe_dump(experiment))
    _run([panonav, "evaluate", "fleer-pose.yaml", "--dataset", "ds", "--out", "report"], work, env, 600)
    assert (work / "report" / "report.md").is_file()
