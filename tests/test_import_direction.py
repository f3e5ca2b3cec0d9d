"""Import direction: models <- library <- {trajopt, player}; player never loads CasADi."""

import subprocess
import sys

PLAYER_MODULES = [
    "player",
    "player.__main__",
    "player.control",
    "player.gait",
    "player.safety",
    "player.locomotion",
    "player.perception",
    "player.mission",
    "player.logging",
    "player.mujoco_backend",
    "player.transition_playback",
    "player.stand_controller",
]


def loaded_after(modules: list[str]) -> set[str]:
    code = (
        "import importlib, sys\n"
        f"for name in {modules!r}: importlib.import_module(name)\n"
        "print('\\n'.join(sys.modules))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    return set(result.stdout.split())


def test_player_loads_neither_trajopt_nor_casadi():
    loaded = loaded_after(PLAYER_MODULES)
    assert "player.safety" in loaded  # the imports really ran
    assert not {m for m in loaded if m == "casadi" or m.startswith(("casadi.", "trajopt"))}


def test_trajopt_does_not_load_player():
    loaded = loaded_after(["trajopt", "trajopt.__main__"])
    assert "trajopt" in loaded
    assert not {m for m in loaded if m == "player" or m.startswith("player.")}


def test_models_and_library_load_neither():
    loaded = loaded_after(["models", "library"])
    assert not {m for m in loaded if m.split(".")[0] in {"player", "trajopt", "casadi"}}
