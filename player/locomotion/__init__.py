"""Locomotion on one tray: the quasi-static walker that ties the safety filter, the
footstep planner and the whole-body controller together (paper sec. III-A to III-C)."""

from player.locomotion.route import RouteConfig, default_route
from player.locomotion.stack import LocomotionStack
from player.locomotion.walker import QuasiStaticWalker, WalkerConfig

__all__ = ["LocomotionStack", "QuasiStaticWalker", "RouteConfig", "WalkerConfig", "default_route"]
