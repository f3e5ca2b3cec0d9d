"""``python -m trajopt build``: exit codes and messages when it cannot finish."""

from __future__ import annotations

from pathlib import Path

import pytest

import trajopt.build
from trajopt.__main__ import main


def test_an_interrupted_build_says_so_and_writes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(trajopt.build, "build_library", interrupted)
    assert main(["build", "--out", str(tmp_path)]) == 130
    assert "interrupted: no library file written" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_missing_column_file_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nowhere.toml"
    assert main(["build", "--column", str(missing), "--out", str(tmp_path)]) == 2
    assert "nowhere.toml" in capsys.readouterr().err
