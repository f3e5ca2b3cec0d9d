r"""``TrajectorySampler``: the desired state and feed-forward torque at any time, at 1 kHz.

Between knots :math:`t_k \le t < t_{k+1}`, with :math:`s = (t - t_k) / (t_{k+1} - t_k)`:

.. math::

    v_d = (1 - s) v_k + s v_{k+1}, \qquad \tau_{ff} = (1 - s) \tau_k + s \tau_{k+1},

and the same linear rule for the base position, the joint positions and the contact
forces. The base quaternion is interpolated by spherical linear interpolation,

.. math::

    \mathrm{quat}_d = \frac{\sin((1 - s)\theta)}{\sin\theta} a_k
        + \frac{\sin(s\theta)}{\sin\theta} b_{k+1}, \qquad \cos\theta = a_k \cdot b_{k+1},

where :math:`b_{k+1} = \pm \mathrm{quat}_{k+1}` is signed so that :math:`a_k \cdot b_{k+1} \ge 0`
(the short way round). The result is unit norm, rotates at a constant rate between
knots, and is exact at the knots (up to the quaternion's sign, which is not a rotation).
Linear interpolation was chosen over cubic Hermite (which would use v): it needs no
Lie-group exponential, it never overshoots the joint limits the optimiser enforced at the
knots, and at the optimiser's knot spacing the difference is below the tracking error.

Outside ``[t_0, t_N-1]`` the sampler clamps to the first or last knot. Every method writes
into caller-owned buffers; the per-call work is a bisection on a Python list, a few
in-place numpy ufuncs on precomputed rows and scalar arithmetic: no array is allocated.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from library.trajectory import CONTACT_NAMES, Trajectory

SLERP_LINEAR_BELOW = 1e-9  # [rad] below this quaternion angle, normalised lerp is used


class TrajectorySampler:
    """Samples q_d, v_d, tau_ff, contact forces and the contact state of a trajectory."""

    def __init__(self, trajectory: Trajectory) -> None:
        """Precompute the knot rows and per-interval slopes and slerp constants.

        Args:
            trajectory: the trajectory, in whatever frame it will be played
                (see :func:`library.frames.trajectory_in_world`).
        """
        self.trajectory = trajectory
        t = np.asarray(trajectory.t, dtype=float)
        self.nq, self.nv = trajectory.q.shape[1], trajectory.v.shape[1]
        self.n_act = trajectory.tau.shape[1]
        self._times = [float(x) for x in t]
        self._inv_dt = [float(x) for x in 1.0 / np.diff(t)]
        self._q, self._dq = _rows_and_slopes(trajectory.q)
        self._v, self._dv = _rows_and_slopes(trajectory.v)
        self._tau, self._dtau = _rows_and_slopes(trajectory.tau)
        self._f, self._df = _rows_and_slopes(trajectory.contact_forces)
        quat = np.array(trajectory.q[:, 3:7], dtype=float)
        self._quat_a: list[tuple[float, ...]] = []
        self._quat_b: list[tuple[float, ...]] = []
        self._theta: list[float] = []
        self._inv_sin: list[float] = []
        for k in range(len(self._times) - 1):
            a, b = quat[k], quat[k + 1]
            if float(a @ b) < 0.0:
                b = -b
            theta = math.acos(min(1.0, float(a @ b) / float(np.linalg.norm(a) * np.linalg.norm(b))))
            self._quat_a.append(tuple(float(x) for x in a))
            self._quat_b.append(tuple(float(x) for x in b))
            self._theta.append(theta)
            self._inv_sin.append(1.0 / math.sin(theta) if theta > SLERP_LINEAR_BELOW else 0.0)
        phases = trajectory.schedule.phases
        self._phase_starts = [p.start for p in phases]
        self._phase_active = [
            np.array([n in p.active for n in CONTACT_NAMES], dtype=bool) for p in phases
        ]
        self._k = 0
        self._s = 0.0

    @property
    def start_time(self) -> float:
        """[s] first knot time."""
        return self._times[0]

    @property
    def end_time(self) -> float:
        """[s] last knot time."""
        return self._times[-1]

    def buffers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Fresh output buffers q (nq,), v (nv,), tau (n_act,) to reuse at every call."""
        return np.zeros(self.nq), np.zeros(self.nv), np.zeros(self.n_act)

    def sample(self, t: float, q_out: np.ndarray, v_out: np.ndarray, tau_out: np.ndarray) -> None:
        """Write q_d (nq,), v_d (nv,) and tau_ff (n_act,) [N m or N] at time ``t`` [s]."""
        self._locate(t)
        k, s = self._k, self._s
        _lerp(self._q[k], self._dq[k], s, q_out)
        _lerp(self._v[k], self._dv[k], s, v_out)
        _lerp(self._tau[k], self._dtau[k], s, tau_out)
        if s == 0.0:
            return  # exactly a knot: the copied row already holds its quaternion
        a, b, theta = self._quat_a[k], self._quat_b[k], self._theta[k]
        if theta > SLERP_LINEAR_BELOW:
            wa = math.sin((1.0 - s) * theta) * self._inv_sin[k]
            wb = math.sin(s * theta) * self._inv_sin[k]
        else:
            wa, wb = 1.0 - s, s
        x = wa * a[0] + wb * b[0]
        y = wa * a[1] + wb * b[1]
        z = wa * a[2] + wb * b[2]
        w = wa * a[3] + wb * b[3]
        inv_norm = 1.0 / math.sqrt(x * x + y * y + z * z + w * w)
        q_out[3] = x * inv_norm
        q_out[4] = y * inv_norm
        q_out[5] = z * inv_norm
        q_out[6] = w * inv_norm

    def sample_contact_forces(self, t: float, out: np.ndarray) -> None:
        """Write the contact forces (n_contacts, 3) [N] at time ``t`` [s], linear in time."""
        self._locate(t)
        _lerp(self._f[self._k], self._df[self._k], self._s, out)

    def contact_state(self, t: float, out: np.ndarray) -> int:
        """Write which contacts of :data:`CONTACT_NAMES` are active (n_contacts,) bool at ``t``.

        At a phase boundary the later phase holds. Returns the phase index.
        """
        phase = bisect.bisect_right(self._phase_starts, t) - 1
        if phase < 0:
            phase = 0
        np.copyto(out, self._phase_active[phase])
        return phase

    def _locate(self, t: float) -> None:
        """Set ``_k`` (knot row) and ``_s`` in [0, 1); clamped outside the grid."""
        times = self._times
        if t <= times[0]:
            self._k, self._s = 0, 0.0
        elif t >= times[-1]:
            self._k, self._s = len(times) - 1, 0.0
        else:
            k = bisect.bisect_right(times, t) - 1
            self._k, self._s = k, (t - times[k]) * self._inv_dt[k]


def _rows_and_slopes(array: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Private copies of the knot rows and of the differences to the next row (zero last)."""
    rows = np.array(array, dtype=float)
    slopes = np.zeros_like(rows)
    slopes[:-1] = rows[1:] - rows[:-1]
    return list(rows), list(slopes)


def _lerp(row: np.ndarray, slope: np.ndarray, s: float, out: np.ndarray) -> None:
    if s == 0.0:
        np.copyto(out, row)
    else:
        np.multiply(slope, s, out=out)
        np.add(out, row, out=out)
