"""``octopath`` turns every error into one line on stderr and exit code 2 (issue 15, item 5);
``--debug`` shows the traceback."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import octopath.cli as cli
from octopath.data.pcd import write_pcd


def test_cli_export_of_a_pcd_is_one_line_and_exit_2(tmp_path: Path, capsys):
    pytest.importorskip("torch")
    pcd = tmp_path / "some.pcd"
    write_pcd(pcd, {"x": np.zeros(3, np.float32)})
    assert cli.main(["export", str(pcd), str(tmp_path / "out")]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("octopath export: ") and str(pcd) in lines[0]
    assert "not a model written by `octopath train`" in lines[0]
    assert not (tmp_path / "out").exists()
    assert cli.main(["--debug", "export", str(pcd), str(tmp_path / "out")]) == 2
    debug = capsys.readouterr().err
    assert "Traceback (most recent call last)" in debug and debug.splitlines()[-1] == lines[0]


def test_cli_bench_latency_of_a_missing_model_is_one_line(tmp_path: Path, capsys):
    pytest.importorskip("onnxruntime")
    assert cli.main(["bench-latency", str(tmp_path / "ONNX"), "--iterations", "0"]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("octopath bench-latency: ")
    assert "ONNX" in lines[0]


class PanicException(BaseException):
    """Like PyO3's: derived from BaseException, so `except Exception` misses it."""


@pytest.mark.parametrize(
    ("error", "line"),
    [
        (ValueError("x.pcd: bad\nsecond line"), "x.pcd: bad; second line"),
        (FileNotFoundError(2, "No such file or directory", "a.bag"),
         "[Errno 2] No such file or directory: 'a.bag'"),
        (KeyError("a.bag: no topic '/x'"), "a.bag: no topic '/x'"),
        (MemoryError("grid of 1e12 cells"), "grid of 1e12 cells"),
        (IndexError("index 3 is out of bounds"), "IndexError: index 3 is out of bounds"),
        (PanicException("capacity overflow"), "PanicException: capacity overflow"),
        (RuntimeError(), "RuntimeError"),
    ],
)  # fmt: skip
def test_cli_turns_every_error_into_one_line(monkeypatch, capsys, error, line):
    def fail(args):
        raise error

    monkeypatch.setattr(cli, "_inspect", fail)
    assert cli.main(["inspect", "anything"]) == 2
    err = capsys.readouterr().err
    assert err == f"octopath inspect: {line}\n"


def test_cli_interrupt_exits_130(monkeypatch, capsys):
    def stop(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_inspect", stop)
    assert cli.main(["inspect", "anything"]) == 130
    assert capsys.readouterr().err == "octopath inspect: interrupted\n"


def test_cli_debug_prints_the_traceback(monkeypatch, capsys):
    def fail(args):
        raise IndexError("deep")

    monkeypatch.setattr(cli, "_inspect", fail)
    assert cli.main(["--debug", "inspect", "anything"]) == 2
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "in fail" in err
    assert err.splitlines()[-1] == "octopath inspect: IndexError: deep"
