"""The library sits between models and {trajopt, player}: it must not import them or CasADi."""

from __future__ import annotations

import subprocess
import sys


def test_library_imports_neither_casadi_nor_trajopt_nor_player():
    code = (
        "import sys, library\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
        "{'casadi', 'trajopt', 'player', 'mujoco', 'h5py'})\n"
        "print(','.join(bad))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert result.stdout.strip() == ""
