"""CBF safety filter of the base velocity command (paper section III-A).

``SafetyFilter.from_column(column, tray_index, dt)`` builds it once (``dt`` [s], the
backend's control period); ``solve(phi, xi)`` runs every tick in closed form (no cvxpy, no
numpy arrays per tick).
"""

from player.safety.config import SafetyFilterConfig
from player.safety.exceptions import SafetyFilterError
from player.safety.manway_barrier import ManwayBarrier
from player.safety.planar_qp import solve_planar_cbf_qp
from player.safety.rim_barrier import RimBarrier
from player.safety.safety_filter import SafetyFilter, SafetyFilterResult, barriers_of_tray

__all__ = [
    "ManwayBarrier",
    "RimBarrier",
    "SafetyFilter",
    "SafetyFilterConfig",
    "SafetyFilterError",
    "SafetyFilterResult",
    "barriers_of_tray",
    "solve_planar_cbf_qp",
]
