"""``python -m models show`` serves the scene in Meshcat and prints its URL."""

import subprocess
import sys


def test_show_prints_the_meshcat_url():
    result = subprocess.run(
        [sys.executable, "-m", "models", "show", "--seconds", "0"],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    assert "Meshcat: open http://127.0.0.1:" in result.stdout


def test_show_refuses_a_bad_column_by_name(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('tray_radius = "35 in"\n')
    result = subprocess.run(
        [sys.executable, "-m", "models", "show", "--column", str(bad), "--seconds", "0"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode != 0
    assert str(bad) in result.stderr and "trays" in result.stderr
