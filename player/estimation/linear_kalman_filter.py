r"""``LinearKalmanFilter``: base position and velocity from the IMU and the leg kinematics.

The linear Kalman filter of Bledt et al. 2018 (MIT Cheetah 3, sec. IV) as legged_control's
``KalmanFilterEstimate`` implements it, in SI units, with a slip gate and a position fix.
The orientation is not estimated: the IMU's own filter gives the rotation base -> world
:math:`R`, an input of every update.

**State** (18,), all in the world frame: the base position :math:`p` [m], the base velocity
:math:`v` [m/s] and the four foot-sphere centres :math:`p_i` [m] (FL, FR, RL, RR).

**Process**, over a period :math:`\Delta t` with the accelerometer's specific force
:math:`f` (base frame) and :math:`g = (0, 0, -g_0)`:

.. math::

    a = R f + g, \qquad
    p^- = p + v \Delta t + \tfrac12 a \Delta t^2, \qquad
    v^- = v + a \Delta t, \qquad p_i^- = p_i,

    P^- = A P A^\top + Q, \qquad
    Q = \operatorname{diag}(\sigma_p^2 I_3, \sigma_a^2 I_3, s_i \sigma_f^2 I_3)\,\Delta t,

with :math:`A` the identity plus :math:`\Delta t\, I_3` from :math:`v` to :math:`p`,
:math:`\sigma_p, \sigma_a, \sigma_f` the densities ``position_noise_density``,
``acceleration_noise_density``, ``foot_noise_density`` and :math:`s_i = 1` for a trusted
stance foot, ``swing_noise_factor`` otherwise (a diagonal :math:`Q`, as legged_control's).

**Measurements** (28,) per foot, from the leg kinematics of the measured joints: the foot
in the base frame :math:`p_i^b(q)` and its velocity relative to the base
:math:`J_i \dot q_i` (both base frame), the gyro's :math:`\omega` (base frame):

.. math::

    y_{p,i} = -R\, p_i^b = p - p_i, \qquad
    y_{v,i} = -R\,(\omega \times p_i^b + J_i \dot q_i) = v, \qquad
    y_{z,i} = h_i + r_f = p_{i,z},

the last a stance foot's height on a plate of known height :math:`h_i` (optional), with
:math:`r_f` the foot radius. The second says that a stance foot does not move in the world.
The measurement noise is :math:`R_y = \operatorname{diag}(\sigma_{y,p}^2 I_{12},
\sigma_{y,v}^2 I_{12}, \sigma_{y,z}^2 I_4)`, each foot's rows times ``swing_noise_factor``
when the foot is not trusted. The update is the standard one,

.. math::

    S = H P^- H^\top + R_y, \quad K = P^- H^\top S^{-1}, \quad
    x = x^- + K (y - H x^-), \quad P = P^- - K S K^\top,

:math:`S` by Cholesky (LAPACK ``dposv``), :math:`P` symmetrised against rounding every 64
updates.

**Trusted feet.** A foot is trusted in an update when the caller says it is in contact
(gait schedule and foot-force sensor, see :func:`contact_from`), its measured normal force
(when given) is at least ``min_foot_force``, and its velocity innovation passes the slip
gate,

.. math::

    d_i^2 = e_i^\top (P^-_{vv} + \sigma_{y,v}^2 I)^{-1} e_i \le \chi^2_{gate}, \qquad
    e_i = y_{v,i} - v^-.

A foot that fails is treated as swing and counted (``slip_rejections``,
``force_rejections``), and stays untrusted, still counted, until it has passed the gate
``slip_release_updates`` times in a row or left contact: a slipping foot that the filter
trusted even once would pull :math:`v^-` towards itself and hide in its own innovation.
When every candidate foot fails, the prediction is the outlier (a push, an impact), so all
of them are kept (``gate_overrides``). An untrusted foot's inflated noise makes the filter
ignore its kinematics; its state follows the base.

**Position fix.** :meth:`LinearKalmanFilter.anchor` is a standard update with
:math:`y = p_{xy}` or :math:`p` (e.g. from a manway detection, converted to the world by
the caller); the feet move with the base through their correlation.

**Faults.** A non-finite input, a period outside ``(0, max_dt]``, or a covariance whose
position or velocity standard deviation or base trace passes the configured bound raises
:class:`~player.exceptions.EstimatorError` naming it; after a divergence, :meth:`reset`.

**Cost.** Every buffer is preallocated; per update numpy allocates only small temporaries
and the (28, 18) solution :math:`K^\top`; the slip gate's 3 x 3 inverse is in Python
floats: about 75 us per update on the development machine (the test prints it).

**Assumption.** The accelerometer sits at the base origin (the A1's IMU is within a few
centimetres of it; the lever arm's centripetal and tangential terms are not modelled).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.linalg.lapack import dposv as _cholesky_solve

from player.estimation.estimator_config import EstimatorConfig
from player.exceptions import EstimatorError

N_FEET = 4
N_STATE = 6 + 3 * N_FEET  # p, v, four feet
N_MEASUREMENT = 7 * N_FEET  # relative positions, velocities, heights
DEFAULT_CONFIG = EstimatorConfig()
_SYMMETRISE_EVERY = 64  # updates between symmetrisations of P (its asymmetry is rounding)


def contact_from(scheduled: np.ndarray, foot_force: np.ndarray, threshold: float) -> np.ndarray:
    """Feet (4,) bool in contact: scheduled in stance and pressing at least ``threshold``.

    Args:
        scheduled: (4,) bool, the gait schedule's stance flags (FL, FR, RL, RR).
        foot_force: (4,) [N] the foot sensors' normal forces.
        threshold: [N] the least force of a foot in contact.
    """
    return np.logical_and(scheduled, np.asarray(foot_force) >= threshold)


def _measurement_matrix() -> np.ndarray:
    """H (28, 18) of the module docstring."""
    H = np.zeros((N_MEASUREMENT, N_STATE))
    eye = np.eye(3)
    for i in range(N_FEET):
        foot = slice(6 + 3 * i, 9 + 3 * i)
        H[3 * i : 3 * i + 3, 0:3] = eye
        H[3 * i : 3 * i + 3, foot] = -eye
        H[12 + 3 * i : 15 + 3 * i, 3:6] = eye
        H[24 + i, 8 + 3 * i] = 1.0
    return H


class LinearKalmanFilter:
    """Base position and velocity in the world, and the feet, from IMU and leg kinematics.

    The state arrays behind the properties are overwritten by every update (copy them to
    keep a value). Call :meth:`reset` before the first :meth:`update`.

    Args:
        config: noise, gates and fault bounds.

    Attributes:
        slip_rejections: (4,) int, per foot, updates in which a foot given in contact
            failed the slip gate.
        force_rejections: (4,) int, per foot, updates in which a foot given in contact
            pressed less than ``config.min_foot_force``.
        gate_overrides: updates in which every candidate foot failed the gate and all were
            kept.
        trusted: (4,) bool, the feet the last update treated as stance.
        slip_distance: (4,) [-] the last update's squared Mahalanobis distances
            :math:`d_i^2` of the velocity innovations (every foot, trusted or not).
    """

    def __init__(self, config: EstimatorConfig = DEFAULT_CONFIG) -> None:
        self.config = config
        self._x = np.zeros(N_STATE)
        self._P = np.eye(N_STATE)
        self._H = _measurement_matrix()
        self._Ht = np.ascontiguousarray(self._H.T)
        self._A = np.eye(N_STATE)
        self._A_dt = 0.0
        self._y = np.zeros(N_MEASUREMENT)
        self._hx = np.zeros(N_MEASUREMENT)
        self._innovation = np.zeros(N_MEASUREMENT)
        self._PHt = np.zeros((N_STATE, N_MEASUREMENT))
        self._S = np.zeros((N_MEASUREMENT, N_MEASUREMENT))
        self._AP = np.zeros((N_STATE, N_STATE))
        self._correction = np.zeros((N_STATE, N_STATE))
        self._skew = np.zeros((3, 3))
        self._minus_rt = np.zeros((3, 3))
        self._relative_velocity = np.zeros((N_FEET, 3))
        self._q_v = config.acceleration_noise_density**2
        self._r_v = config.foot_velocity_noise**2
        self._noise = _noise_table(config)
        self._updates = 0
        # Views into the buffers above (the buffers are only ever written in place).
        self._p, self._v = self._x[0:3], self._x[3:6]
        self._feet = self._x[6:].reshape(N_FEET, 3)
        self._P_diagonal = self._P.ravel()[:: N_STATE + 1]
        self._S_diagonal = self._S.ravel()[:: N_MEASUREMENT + 1]
        self._y_position = self._y[0:12].reshape(N_FEET, 3)
        self._y_velocity = self._y[12:24].reshape(N_FEET, 3)
        self.slip_rejections = np.zeros(N_FEET, dtype=np.int64)
        self.force_rejections = np.zeros(N_FEET, dtype=np.int64)
        self.gate_overrides = 0
        self.trusted = np.zeros(N_FEET, dtype=bool)
        self.slip_distance = np.zeros(N_FEET)
        self._slipping = [False] * N_FEET  # failed the gate in this stance, not yet released
        self._passes = [0] * N_FEET  # gate passes in a row since
        self._is_reset = False

    @property
    def position_base_in_world(self) -> np.ndarray:
        """(3,) [m] the base position in the world (a view, overwritten per update)."""
        return self._p

    @property
    def velocity_base_in_world(self) -> np.ndarray:
        """(3,) [m/s] the base velocity in the world frame (a view)."""
        return self._v

    @property
    def position_feet_in_world(self) -> np.ndarray:
        """(4, 3) [m] the foot-sphere centres in the world, FL, FR, RL, RR (a view)."""
        return self._feet

    @property
    def state(self) -> np.ndarray:
        """(18,) the whole state: base position, base velocity, feet (a view)."""
        return self._x

    @property
    def covariance(self) -> np.ndarray:
        """(18, 18) the state's covariance [m^2, m^2/s, m^2/s^2] (a view)."""
        return self._P

    def reset(
        self,
        position_base_in_world: np.ndarray,
        velocity_base_in_world: np.ndarray,
        position_feet_in_world: np.ndarray,
        covariance: np.ndarray | None = None,
    ) -> None:
        """Start (or restart) the filter from a known state.

        Also the way to move the whole estimate into a new frame (e.g. a new tray's): give
        the state there. The rejection counters are kept.

        Args:
            position_base_in_world: (3,) [m].
            velocity_base_in_world: (3,) [m/s].
            position_feet_in_world: (4, 3) [m] foot-sphere centres.
            covariance: (18, 18) the state's covariance; by default diagonal from the
                config's ``initial_*_std``.

        Raises:
            EstimatorError: an input is not finite.
            ValueError: an input has the wrong shape.
        """
        position = _checked("position_base_in_world", position_base_in_world, (3,))
        velocity = _checked("velocity_base_in_world", velocity_base_in_world, (3,))
        feet = _checked("position_feet_in_world", position_feet_in_world, (N_FEET, 3))
        config = self.config
        if covariance is None:
            self._P.fill(0.0)
            self._P_diagonal[0:3] = config.initial_position_std**2
            self._P_diagonal[3:6] = config.initial_velocity_std**2
            self._P_diagonal[6:] = config.initial_foot_std**2
        else:
            self._P[:] = _checked("covariance", covariance, (N_STATE, N_STATE))
        self._p[:] = position
        self._v[:] = velocity
        self._feet[:] = feet
        self.trusted.fill(False)
        self._slipping[:] = [False] * N_FEET
        self._passes[:] = [0] * N_FEET
        self._is_reset = True

    def update(
        self,
        dt: float,
        rotation_base_to_world: np.ndarray,
        acceleration_imu_in_base: np.ndarray,
        angular_velocity_in_base: np.ndarray,
        position_feet_in_base: np.ndarray,
        velocity_feet_from_joints_in_base: np.ndarray,
        contact: np.ndarray,
        plate_height: float | np.ndarray | None = None,
        foot_force: np.ndarray | None = None,
    ) -> None:
        """Predict over ``dt`` with the accelerometer, then correct with the legs.

        Args:
            dt: [s] the period since the last update, in ``(0, max_dt]``.
            rotation_base_to_world: (3, 3) R, from the IMU's orientation estimate.
            acceleration_imu_in_base: (3,) [m/s^2] the accelerometer's specific force
                (a standing robot reads :math:`-R^\\top g`, about +9.81 along z).
            angular_velocity_in_base: (3,) [rad/s] the gyroscope.
            position_feet_in_base: (4, 3) [m] each foot-sphere centre in the base frame
                from the joint angles (``LegKinematics.points(q)[4]``).
            velocity_feet_from_joints_in_base: (4, 3) [m/s] each foot's velocity relative
                to the base from the joint rates, :math:`J_i \\dot q_i` (the columns of
                ``LegKinematics.jacobian`` times the rates); the filter adds
                :math:`\\omega \\times p_i^b`.
            contact: (4,) bool, the feet the caller takes to be in stance.
            plate_height: [m] world height of the plate the stance feet stand on, one
                value or one per foot (4,); ``None`` for no height measurement.
            foot_force: (4,) [N] the foot sensors' normal forces; when given, a foot in
                ``contact`` pressing less than ``config.min_foot_force`` is untrusted.

        Raises:
            EstimatorError: an input is not finite, ``dt`` is out of range, the filter was
                never reset, or the covariance diverged (the message names it).
            ValueError: an input has the wrong shape.
        """
        if not self._is_reset:
            raise EstimatorError("LinearKalmanFilter.update before reset")
        R, f, w = rotation_base_to_world, acceleration_imu_in_base, angular_velocity_in_base
        feet_b, feet_v = position_feet_in_base, velocity_feet_from_joints_in_base
        if (
            R.shape != (3, 3)
            or f.shape != (3,)
            or w.shape != (3,)
            or feet_b.shape != (N_FEET, 3)
            or feet_v.shape != (N_FEET, 3)
            or contact.shape != (N_FEET,)
        ):
            raise ValueError(
                "LinearKalmanFilter.update: shapes R (3, 3), acceleration (3,), angular "
                "velocity (3,), feet (4, 3), feet velocity (4, 3), contact (4,) expected, got "
                f"{R.shape}, {f.shape}, {w.shape}, {feet_b.shape}, {feet_v.shape}, "
                f"{contact.shape}"
            )
        config, x, P, y = self.config, self._x, self._P, self._y
        if not (math.isfinite(dt) and 0.0 < dt <= config.max_dt):
            raise EstimatorError(f"update period dt = {dt} s is outside (0, {config.max_dt}]")

        # Measurements y, which do not depend on the state. A non-finite input makes y or a
        # non-finite (NaN and inf survive the products and sums), so two sums check all.
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
        fx, fy, fz = f.tolist()
        ax = r00 * fx + r01 * fy + r02 * fz
        ay = r10 * fx + r11 * fy + r12 * fz
        az = r20 * fx + r21 * fy + r22 * fz - config.gravity
        wx, wy, wz = w.tolist()
        skew = self._skew
        skew[0, 1], skew[0, 2], skew[1, 2] = -wz, wy, -wx
        skew[1, 0], skew[2, 0], skew[2, 1] = wz, -wy, wx
        minus_rt = self._minus_rt
        np.negative(R.T, out=minus_rt)
        np.matmul(feet_b, minus_rt, out=self._y_position)  # -R p_i^b, as rows
        relative = self._relative_velocity
        np.matmul(feet_b, skew, out=relative)  # -(omega x p_i^b), as rows
        np.subtract(feet_v, relative, out=relative)
        np.matmul(relative, minus_rt, out=self._y_velocity)
        if plate_height is not None:
            np.add(plate_height, config.foot_radius, out=y[24:])
        else:
            y[24:] = 0.0
        forces = None if foot_force is None else foot_force.tolist()
        total = float(y.sum()) + ax + ay + az + (0.0 if forces is None else sum(forces))
        if not math.isfinite(total):
            self._raise_non_finite(R, f, w, feet_b, feet_v, plate_height, foot_force)

        # State prediction, and the innovation y - H x^-.
        px, py, pz, vx, vy, vz = x[0:6].tolist()
        half_dt2 = 0.5 * dt * dt
        x[0:6] = (
            px + vx * dt + ax * half_dt2,
            py + vy * dt + ay * half_dt2,
            pz + vz * dt + az * half_dt2,
            vx + ax * dt,
            vy + ay * dt,
            vz + az * dt,
        )
        np.matmul(self._H, x, out=self._hx)
        np.subtract(y, self._hx, out=self._innovation)
        if plate_height is None:
            self._innovation[24:] = 0.0

        # Trusted feet: in contact, pressing, and passing the slip gate, whose 3 x 3 matrix
        # G = P_vv^- + sigma^2 I is inverted by cofactors (Python floats beat numpy here).
        # A P A^T leaves P_vv alone, so P_vv^- = P_vv + Q_v.
        diagonal = self._q_v * dt + self._r_v
        (g00, g01, g02), (_, g11, g12), (_, _, g22) = P[3:6, 3:6].tolist()
        g00, g11, g22 = g00 + diagonal, g11 + diagonal, g22 + diagonal
        c00, c01, c02 = g11 * g22 - g12 * g12, g02 * g12 - g01 * g22, g01 * g12 - g02 * g11
        c11, c12, c22 = g00 * g22 - g02 * g02, g01 * g02 - g00 * g12, g00 * g11 - g01 * g01
        inverse_det = 1.0 / (g00 * c00 + g01 * c01 + g02 * c02)
        e = self._innovation[12:24].tolist()
        gate, min_force = config.slip_gate, config.min_foot_force
        release, slipping, passes = config.slip_release_updates, self._slipping, self._passes
        distances = []
        candidates = []
        passed = []
        for i, in_contact in enumerate(contact.tolist()):
            ex, ey, ez = e[3 * i], e[3 * i + 1], e[3 * i + 2]
            distance = inverse_det * (
                c00 * ex * ex
                + c11 * ey * ey
                + c22 * ez * ez
                + 2.0 * (c01 * ex * ey + c02 * ex * ez + c12 * ey * ez)
            )
            distances.append(distance)
            if in_contact and forces is not None and forces[i] < min_force:
                self.force_rejections[i] += 1
                in_contact = False
            ok = in_contact and distance <= gate
            if not in_contact:  # a new stance starts with a clean record
                slipping[i], passes[i] = False, 0
            elif not ok:
                slipping[i], passes[i] = True, 0
            elif slipping[i]:  # passing again: trusted after `release` passes in a row
                passes[i] += 1
                slipping[i] = passes[i] < release
                ok = not slipping[i]
            candidates.append(in_contact)
            passed.append(ok)
        if any(passed):
            for i, (candidate, ok) in enumerate(zip(candidates, passed, strict=True)):
                if candidate and not ok:
                    self.slip_rejections[i] += 1
        elif any(candidates):
            passed = candidates
            slipping[:] = [False] * N_FEET
            self.gate_overrides += 1
        self.slip_distance[:] = distances
        self.trusted[:] = passed
        q_rate, r = self._noise[(*passed, plate_height is not None)]

        # Covariance prediction P = A P A^T + Q.
        if dt != self._A_dt:
            self._A[0:3, 3:6] = dt * np.eye(3)
            self._A_dt = dt
        np.matmul(self._A, P, out=self._AP)
        np.matmul(self._AP, self._A.T, out=P)
        self._P_diagonal += q_rate * dt

        # Update: S = H P H^T + R_y, K^T = S^-1 H P (Cholesky, S is positive definite),
        # x += K e, P -= K S K^T = P H^T K^T.
        PHt, S = self._PHt, self._S
        np.matmul(P, self._Ht, out=PHt)
        np.matmul(self._H, PHt, out=S)
        self._S_diagonal += r
        _, gain_t, info = _cholesky_solve(S, PHt.T)  # S is symmetric: its C order is fine
        if info != 0:
            raise EstimatorError(f"innovation covariance not positive definite (dposv {info})")
        x += self._innovation @ gain_t
        np.matmul(PHt, gain_t, out=self._correction)
        P -= self._correction
        self._updates += 1
        if self._updates % _SYMMETRISE_EVERY == 0:
            np.add(P, P.T, out=P)
            P *= 0.5
        self._check_covariance()

    def anchor(self, position_base_in_world: np.ndarray, covariance: np.ndarray | float) -> float:
        """Fuse a fix of the base position (x, y) or (x, y, z) in the world.

        Args:
            position_base_in_world: (2,) [m] x, y, or (3,) [m] x, y, z.
            covariance: the fix's covariance, (2, 2) or (3, 3) [m^2], or one variance
                [m^2] for every axis.

        Returns:
            The fix's squared Mahalanobis distance to the prediction [-] (chi-square with
            2 or 3 degrees of freedom if the fix and the filter are consistent), for the
            caller to judge an implausible fix.

        Raises:
            EstimatorError: the fix is not finite, or the covariance then diverges.
            ValueError: wrong shapes, or a covariance that is not positive definite.
        """
        if not self._is_reset:
            raise EstimatorError("LinearKalmanFilter.anchor before reset")
        z = np.asarray(position_base_in_world, dtype=float)
        if z.shape not in ((2,), (3,)):
            raise ValueError(f"anchor position must have shape (2,) or (3,), got {z.shape}")
        k = z.size
        if not np.all(np.isfinite(z)):
            raise EstimatorError(f"anchor position is not finite: {z}")
        if np.ndim(covariance) == 0:
            C = float(covariance) * np.eye(k)
        else:
            C = np.asarray(covariance, dtype=float)
        if C.shape != (k, k):
            raise ValueError(f"anchor covariance must have shape ({k}, {k}), got {C.shape}")
        if not np.all(np.isfinite(C)):
            raise EstimatorError(f"anchor covariance is not finite: {C}")
        try:
            np.linalg.cholesky(C)
        except np.linalg.LinAlgError:
            raise ValueError(f"anchor covariance is not positive definite: {C}") from None
        x, P = self._x, self._P
        innovation = z - x[:k]
        S = P[:k, :k] + C
        gain_t = np.linalg.solve(S, P[:k, :])  # (k, 18) = K^T
        distance = float(innovation @ np.linalg.solve(S, innovation))
        x += innovation @ gain_t
        P -= P[:, :k] @ gain_t
        np.add(P, P.T, out=P)
        P *= 0.5
        self._check_covariance()
        return distance

    def _check_covariance(self) -> None:
        """Raise EstimatorError when the state or its covariance diverged."""
        config = self.config
        variances = self._P_diagonal.tolist()
        if not (math.isfinite(sum(variances)) and math.isfinite(sum(self._x.tolist()))):
            raise EstimatorError("state estimate diverged: the state or its covariance is NaN/inf")
        position_variance = max(variances[0:3])
        if position_variance > config.max_position_std**2:
            raise EstimatorError(
                f"base position diverged: std {math.sqrt(position_variance):.3g} m exceeds "
                f"max_position_std {config.max_position_std} m"
            )
        velocity_variance = max(variances[3:6])
        if velocity_variance > config.max_velocity_std**2:
            raise EstimatorError(
                f"base velocity diverged: std {math.sqrt(velocity_variance):.3g} m/s exceeds "
                f"max_velocity_std {config.max_velocity_std} m/s"
            )
        trace = sum(variances[0:6])
        if trace > config.max_covariance_trace:
            raise EstimatorError(
                f"base covariance diverged: trace {trace:.3g} exceeds max_covariance_trace "
                f"{config.max_covariance_trace}"
            )
        if min(variances) < 0.0:
            raise EstimatorError("covariance lost positive definiteness: a negative variance")

    @staticmethod
    def _raise_non_finite(
        R: np.ndarray,
        f: np.ndarray,
        w: np.ndarray,
        feet_b: np.ndarray,
        feet_v: np.ndarray,
        plate_height: float | np.ndarray | None,
        foot_force: np.ndarray | None,
    ) -> None:
        """Raise EstimatorError naming the non-finite inputs."""
        inputs = {
            "rotation_base_to_world": R,
            "acceleration_imu_in_base": f,
            "angular_velocity_in_base": w,
            "position_feet_in_base": feet_b,
            "velocity_feet_from_joints_in_base": feet_v,
            "plate_height": plate_height,
            "foot_force": foot_force,
        }
        bad = [
            name
            for name, value in inputs.items()
            if value is not None and not np.all(np.isfinite(value))
        ]
        raise EstimatorError(f"non-finite estimator input: {', '.join(bad) or 'overflow'}")


def _noise_table(config: EstimatorConfig) -> dict[tuple[bool, ...], tuple[np.ndarray, np.ndarray]]:
    """Per (trusted feet, plate known): Q's diagonal per second (18,) and R_y's (28,)."""
    table = {}
    swing = config.swing_noise_factor
    for pattern in itertools.product((False, True), repeat=N_FEET + 1):
        trusted, plate_known = pattern[:N_FEET], pattern[N_FEET]
        q = [config.position_noise_density**2] * 3 + [config.acceleration_noise_density**2] * 3
        r_position, r_velocity, r_height = [], [], []
        for ok in trusted:
            factor = 1.0 if ok else swing
            q += [factor * config.foot_noise_density**2] * 3
            r_position += [factor * config.foot_position_noise**2] * 3
            r_velocity += [factor * config.foot_velocity_noise**2] * 3
            height_factor = factor if plate_known else swing
            r_height.append(height_factor * config.foot_height_noise**2)
        table[pattern] = (np.array(q), np.array(r_position + r_velocity + r_height))
    return table


def _checked(name: str, value: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a float array of ``shape``, finite (else EstimatorError)."""
    array = np.asarray(value, dtype=float)
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise EstimatorError(f"non-finite estimator input: {name}")
    return array
