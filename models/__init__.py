"""The robot (Unitree A1 with a roller arm) and the column it inspects.

One source of truth: :mod:`models.robot_description` generates the URDF that pinocchio
loads and that :mod:`models.mujoco_scene` turns into the MuJoCo model; the column comes from
a TOML file validated by :mod:`models.column`.
"""

from models.column import ColumnGeometry, Manway, Tray, default_column, load_column
from models.exceptions import ColumnConfigError, ModelError, RobotModelError
from models.robot_model import RobotModel, base_roll_pitch
from models.units import INCH

__all__ = [
    "INCH",
    "ColumnConfigError",
    "ColumnGeometry",
    "Manway",
    "ModelError",
    "RobotModel",
    "RobotModelError",
    "Tray",
    "base_roll_pitch",
    "default_column",
    "load_column",
]
