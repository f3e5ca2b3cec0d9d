"""The log's topic names, defined once: every writer and reader imports them."""

STATE = "/state"  # q, v, tau (the demanded torque before clipping): the runner, every tick
CBF = "/cbf"  # phi, h1, h2: the safety filter while walking
FOOTHOLD = "/foothold"  # leg, target: each new footstep plan
LANDED = "/landed"  # leg, position: where a swing foot really came down (measured)
EVENT = "/event"  # text and fields: state changes, goals, faults
COMMAND = "/command"  # q, dq, kp, kd, tau: the motor command, decimated
WALK = "/walk"  # velocity (the filtered nu), qp_solve_us, tick_us: the walking tick, decimated
LOG = "/log"  # foxglove.Log: every event, for Foxglove's log panel
TRANSFORMS = "/tf"  # foxglove.FrameTransforms: world -> base and base -> every link, 50 Hz
SCENE = "/scene"  # foxglove.SceneUpdate: trays, manway boxes, barriers, footholds
TRUTH = "/truth"  # q, v: the simulator's true state beside the estimate (estimator runs), decimated
