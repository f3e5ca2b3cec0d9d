"""``python -m trajopt view NAME`` animates a library trajectory and prints the URL."""

import subprocess
import sys


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "trajopt", "view", *args],
        capture_output=True,
        text=True,
        timeout=180,
    )


def test_view_plays_down_once_and_prints_the_url():
    result = run("down", "--loops", "1")
    assert result.returncode == 0, result.stderr
    assert "Meshcat: open http://127.0.0.1:" in result.stdout and "(down," in result.stdout


def test_view_names_a_missing_trajectory():
    result = run("nosuch", "--loops", "1")
    assert result.returncode == 2
    assert "no trajectory named 'nosuch'" in result.stderr
    assert "available: down, post_down, post_up, pre_down, pre_up, up" in result.stderr


def test_view_chain_loads_the_pre_motion_the_transition_and_the_post_motion():
    result = run("up", "--chain", "--loops", "0")
    assert result.returncode == 0, result.stderr
    assert "(pre_up, up, post_up," in result.stdout
