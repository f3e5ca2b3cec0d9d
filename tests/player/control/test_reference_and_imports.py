"""Reference validation, and the package's import hygiene."""

import subprocess
import sys

import numpy as np
import pytest

from player.control import InvalidReferenceError, WholeBodyReference
from player.exceptions import PlayerError


def good_reference(**changes) -> WholeBodyReference:
    fields = {
        "position_base_in_world": np.zeros(3),
        "rotation_base_to_world": np.eye(3),
        "stance": np.ones(4, dtype=bool),
        "position_feet_in_world": np.zeros((4, 3)),
    }
    fields.update(changes)
    return WholeBodyReference(**fields)


def test_a_good_reference_passes():
    good_reference().check()


@pytest.mark.parametrize(
    ("changes", "named"),
    [
        ({"position_feet_in_world": np.zeros((3, 3))}, "position_feet_in_world"),
        ({"rotation_base_to_world": np.eye(4)}, "rotation_base_to_world"),
        ({"velocity_base_in_world": np.array([0.0, np.nan, 0.0])}, "velocity_base_in_world"),
        ({"stance": np.array([True, False, True, False])}, "stance"),
    ],
)
def test_a_bad_reference_is_named(changes, named):
    with pytest.raises(InvalidReferenceError, match=named) as caught:
        good_reference(**changes).check()
    assert isinstance(caught.value, PlayerError)


def test_importing_the_controllers_loads_neither_casadi_nor_trajopt():
    code = (
        "import sys, player.control; "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('casadi', 'trajopt', 'cvxpy')]; "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
