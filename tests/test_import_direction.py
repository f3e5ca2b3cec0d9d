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
    "player.backends",
    "player.backends.mujoco",
    "player.behaviours",
    "player.runner",
    "player.trials",
    "player.mission.report",
    "player.mission.run",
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


def test_only_the_backends_import_mujoco():
    """Inside player/, a simulator is named only in player/backends/."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "player"
    offenders = []
    for path in root.rglob("*.py"):
        if path.relative_to(root).parts[0] == "backends":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            offenders += [
                f"{path.relative_to(root)}: {n}"
                for n in names
                if n.split(".")[0] == "mujoco" or n == "models.mujoco_scene"
            ]
    assert not offenders
    assert len(list(root.rglob("*.py"))) > 40  # the walk really saw the package


def test_the_player_runs_without_mujoco_until_a_backend_is_chosen():
    loaded = loaded_after(
        [
            "player.perception",
            "player.behaviours",
            "player.runner",
            "player.mission",
            "player.locomotion",
            "player.control",
            "player.backends",
        ]
    )
    assert "player.perception.manway_detector" in loaded
    assert not {m for m in loaded if m == "mujoco" or m.startswith("mujoco.")}
    assert "mujoco" in loaded_after(["player.backends.mujoco"])


def test_trajopt_does_not_load_player():
    loaded = loaded_after(["trajopt", "trajopt.__main__"])
    assert "trajopt" in loaded
    assert not {m for m in loaded if m == "player" or m.startswith("player.")}


def test_models_and_library_load_neither():
    loaded = loaded_after(["models", "library"])
    assert not {m for m in loaded if m.split(".")[0] in {"player", "trajopt", "casadi"}}
