"""Regression tests of issue 17: bad input on the command line becomes one ``panonav: error: ...``
line with exit code 2 (never a traceback, never NaN in JSON); ``--debug`` shows the traceback.

Every case stops before any rendering or training starts, so the whole file runs in seconds.
"""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from agents.cli import main


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def _one_error_line(err: str, *fragments: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("panonav: error: ") and "Traceback" not in err
    for f in fragments:
        assert f in lines[0], lines[0]


@pytest.fixture()
def files(tmp_path):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "bad.yaml").write_text("a: [1,\n")
    (tmp_path / "dup.yaml").write_text("name: a\nname: b\n")
    (tmp_path / "bin.yaml").write_bytes(bytes(range(256)))
    cv2.imwrite(str(tmp_path / "black.png"), np.zeros((48, 288), np.uint8))
    cv2.imwrite(str(tmp_path / "f32.tiff"), np.random.default_rng(0).random((48, 288), np.float32))
    return tmp_path


@pytest.mark.parametrize(("argv", "fragments"), [
    # --out: an existing file, a file as parent, no extension (before any work starts)
    (["render", "--scene", "computer-lab", "--out", "{d}/afile/x.png"], ["--out", "is a file"]),
    (["render", "--scene", "computer-lab", "--out", "{d}/noext"], ["--out", "expected a file name"]),
    (["scenes", "gallery", "--out", "{d}/afile"], ["--out", ".png"]),
    (["scenes", "export", "computer-lab", "--out", "{d}/afile"], ["--out", "existing file"]),
    (["dataset", "generate", "fleer-small", "--out", "{d}/afile"], ["--out", "existing file"]),
    (["evaluate", "fleer-pose", "--dataset", "{d}", "--out", "{d}/afile/r"], ["--out", "is a file"]),
    (["homing", "run", "--episodes", "1", "--out", "{d}/afile"], ["--out", "existing file"]),
    (["train", "hybrid", "hybrid-vc-small", "--dataset", "{d}", "--out", "{d}/afile"], ["--out"]),
    # numbers: finite and in range, the option named
    (["render", "--scene", "computer-lab", "--yaw", "nan", "--out", "{d}/a.png", "--json"],
     ["--yaw", "finite"]),
    (["render", "--scene", "computer-lab", "--tilt-y", "nan", "--out", "{d}/a.png"], ["--tilt-y"]),
    (["render", "--scene", "computer-lab", "--yaw", "1e308", "--out", "{d}/a.png"], ["--yaw", "[-360, 360]"]),
    (["localization", "run", "--episodes", "0"], ["--episodes"]),
    (["scenes", "gallery", "--variants", "-2", "--out", "{d}/g.png"], ["--variants"]),
    (["scenes", "gallery", "--variants", "0", "--out", "{d}/g.png"], ["--variants"]),
    (["bench", "render", "--seconds", "-1"], ["--seconds"]),
    (["bench", "render", "--seconds", "nan"], ["--seconds", "finite"]),
    (["homing", "run", "--seed", "-1"], ["--seed"]),
    (["localization", "run", "--spacing", "nan"], ["--spacing"]),
    (["dataset", "generate", "fleer-small", "--out", "{d}/o", "--workers", "0"], ["--workers"]),
    # YAML: malformed, duplicate keys, binary
    (["evaluate", "{d}/bad.yaml", "--dataset", "{d}", "--out", "{d}/r"], ["bad.yaml", "malformed YAML"]),
    (["train", "hybrid", "{d}/bad.yaml", "--dataset", "{d}", "--out", "{d}/r"], ["bad.yaml", "malformed"]),
    (["evaluate", "{d}/dup.yaml", "--dataset", "{d}", "--out", "{d}/r"], ["dup.yaml", "duplicate key"]),
    (["train", "hybrid", "{d}/bin.yaml", "--dataset", "{d}", "--out", "{d}/r"], ["bin.yaml", "not a YAML"]),
    # images: constant, unsupported dtype
    (["home", "{d}/black.png", "{d}/black.png", "--json"], ["black.png", "constant image"]),
    (["home", "{d}/f32.tiff", "{d}/f32.tiff"], ["f32.tiff", "dtype float32", "8-bit"]),
    # argparse errors are one line too
    (["render", "--scene"], ["render", "--scene"]),
    (["home", "a.png", "b.png", "--backend", "gpu"], ["--backend", "invalid choice"]),
])
def test_bad_input_is_one_error_line_exit_2(files, capsys, argv, fragments):
    code, out, err = _run([a.format(d=files) for a in argv], capsys)
    assert code == 2, (out, err)
    _one_error_line(err, *fragments)
    assert "NaN" not in out


def test_debug_shows_the_traceback(files, capsys):
    with pytest.raises(ValueError, match="unknown scene"):
        main(["--debug", "render", "--scene", "no-such-scene", "--out", str(files / "a.png")])
    code, _, err = _run(["render", "--scene", "no-such-scene", "--out", str(files / "a.png")], capsys)
    assert code == 2
    _one_error_line(err, "unknown scene 'no-such-scene'")


def test_an_unexpected_exception_is_one_line_exit_3(capsys):
    import argparse

    from vpr.data.cli_args import EXIT_INTERNAL, run_command

    def broken(_: argparse.Namespace) -> int:
        raise RuntimeError("boom")

    assert run_command(broken, argparse.Namespace()) == EXIT_INTERNAL
    _one_error_line(capsys.readouterr().err, "internal error RuntimeError: boom", "--debug")
    with pytest.raises(RuntimeError):
        run_command(broken, argparse.Namespace(), debug=True)


def test_help_returns_0(capsys):
    assert main(["render", "--help"]) == 0
    assert "--out" in capsys.readouterr().out


def test_dataset_verify_of_a_non_dataset_folder_is_exit_2(tmp_path, capsys):
    code, _, err = _run(["dataset", "verify", str(tmp_path)], capsys)
    assert code == 2
    _one_error_line(err, "not a dataset folder")


def test_json_never_holds_nan():
    from agents.cli import _finite

    assert json.dumps({k: _finite(v) for k, v in {"a": float("nan"), "b": 1.0}.items()}) == \
        '{"a": null, "b": 1.0}'
