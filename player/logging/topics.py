"""The log's topic names, defined once: every writer and reader imports them."""

STATE = "/state"  # q, v, tau (the demanded torque before clipping): the runner, every tick
CBF = "/cbf"  # phi, h1, h2: the safety filter while walking
FOOTHOLD = "/foothold"  # leg, target: each new footstep plan
LANDED = "/landed"  # leg, position: where a swing foot really came down (measured)
EVENT = "/event"  # text and fields: state changes, goals, faults
