"""``CollocationConfig``: the tuned numbers of the transition NLP, with their units."""

from __future__ import annotations

from dataclasses import dataclass, replace


@dataclass(frozen=True, slots=True)
class CollocationConfig:
    """Constraint margins, bounds and cost weights of :func:`build_transition_problem`.

    Attributes:
        friction: [-] Coulomb coefficient mu; the NLP uses the inscribed pyramid
            ``|f_x|, |f_y| <= mu / sqrt(2) f_z``.
        normal_force_max: [N] upper bound on each contact's normal force (scaling only).
        normal_force_min: [-] lower bound on each active contact's normal force, as a
            fraction of the robot's weight m g.
        com_margin: [m] distance the CoM keeps inside every support-polygon edge.
        collision_margin: [m] clearance of every collision sphere from the plates.
        cover: which collision balls (:data:`trajopt.collision_spheres.COVERS`).
        far_wall_height: [m] in the collocation NLP the far part of the upper plate is a
            wall rising this far above the plate (:mod:`trajopt.scene`); the keyframes
            keep the thin slab.
        collision_checks: [-] points inside each interval (besides its knots) where the
            interpolated motion is checked for collisions.
        edge_margin: [m] distance of upper-plate stance points behind the hole's edge.
        ready_edge_margin: [m] the same for the ready stance (the first of *down*, the last
            of *up*): the start tolerance pushes a foot up to 2 cm forward plus 1.1 cm for
            5 deg of yaw, and at 3 cm a start 1 cm forward and 2 deg turned let *up* end
            with a front foot on the edge.
        axle_tilt_max: [-] bound on |world z of the wheel axle| (axle kept horizontal).
        fork_tilt_max: [-] the fork's x axis keeps ``z <= -fork_tilt_max`` (points down).
        base_speed_max: [m/s] bound on each base linear velocity component.
        base_rate_max: [rad/s] bound on each base angular velocity component.
        weight_torque: [-] weight of sum h ||tau / tau_max||^2.
        weight_force: [-] weight of sum h ||f / (m g)||^2.
        weight_acceleration: [s^4 / m^2] weight of sum h ||a||^2.
        weight_smoothness: [-] weight of sum ||(tau_k+1 - tau_k) / tau_max||^2.
        weight_posture: [-] weight of the final legs' distance to the nominal stance [rad^-2].
        weight_duration: [1/s] weight of the total duration.
        swing_lift: [m] height above its plate of a contact one knot after lift-off and
            one knot before touch-down (for a contact with an approach phase: one knot
            before the approach phase starts, or after a departure ends).
        approach_height: [m] height above its plate of a contact at the far knot of its
            approach phase (:class:`trajopt.schedule.Phase`): the wheel is this high at the
            approach's first knot and touches down one short interval later. 6 mm made
            the replayed wheel touch on time; 10 mm made a foot of *up* touch a plate
            (``docs/trajopt-tuning.md``).
        ready_feet_spacing: [m] with a free ("ready") start pose, each front foot at least
            this far ahead of the rear foot on its side.
    """

    friction: float = 0.4
    normal_force_max: float = 400.0
    normal_force_min: float = 0.08
    com_margin: float = 0.02
    collision_margin: float = 0.025
    cover: str = "fine"
    collision_checks: int = 2
    far_wall_height: float = 0.5
    edge_margin: float = 0.03
    ready_edge_margin: float = 0.065
    axle_tilt_max: float = 0.05
    fork_tilt_max: float = 0.5
    base_speed_max: float = 1.0
    base_rate_max: float = 2.0
    weight_torque: float = 1.0
    weight_force: float = 0.1
    weight_acceleration: float = 1e-3
    weight_smoothness: float = 1.0
    weight_posture: float = 1.0
    weight_duration: float = 0.01
    ready_feet_spacing: float = 0.2
    swing_lift: float = 0.03
    approach_height: float = 0.006

    def __post_init__(self) -> None:
        if self.cover not in ("fine", "rough"):
            raise ValueError(f"cover must be 'fine' or 'rough', not {self.cover!r}")
        if self.collision_checks < 0:
            raise ValueError(f"collision_checks must be >= 0, not {self.collision_checks}")

    def rough(self) -> CollocationConfig:
        """The first-stage problem: the rough cover, checked at each interval's midpoint
        only, the far part of the upper plate a thin slab."""
        return replace(self, cover="rough", collision_checks=1, far_wall_height=0.0)
