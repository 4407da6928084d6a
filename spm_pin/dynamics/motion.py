"""User-defined platform motions: sampled orientations (e.g. from a CSV file) and point-to-point motions along
the geodesic between two orientations, each turned into a :class:`~spm_pin.dynamics.Trajectory`.

Shapes: n samples; per-sample vectors (n, 3); orientations (n, 3, 3); quaternions (n, 4) ordered (w, x, y, z).
Radians and seconds; angular velocities and accelerations in the base frame.

Rates of sampled orientations (when the samples carry none) come from a cubic spline of the unit quaternions:
the quaternion components are interpolated by a not-a-knot cubic spline in time, projected back on the unit
sphere (q = p / |p|), and omega = 2 Im(q_dot q*), omega_dot = 2 Im(q_ddot q*) (base frame). The chart has no
singularity (unlike the angles of Eq. 1, whose azimuth is undefined at tilt 0), and the errors are those of a
cubic spline: O(h^3) for omega and O(h^2) for omega_dot, h the sample spacing (docs/configuration.md,
'Motion files').
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..errors import SingularityError, UnreachableError
from ..kinematics.ik import inverse_kinematics, u_axes
from ..kinematics.jacobians import jacobians, normalized_det_a
from ..kinematics.orientation import orientation_angles, orientation_matrix, rodrigues_batch
from ..kinematics.rates import input_rates
from .trajectory import Trajectory

__all__ = [
    "PROFILES",
    "MIN_SPLINE_SAMPLES",
    "PARALLEL_TOL",
    "PointToPointMotion",
    "SampledMotion",
    "UnreachableMotionError",
    "profile_values",
    "geodesic_motion",
    "rotation_quaternions",
    "spline_rates",
    "motion_trajectory",
    "sampled_trajectory",
    "point_to_point_trajectory",
    "user_trajectory",
]

Array = NDArray[np.float64]

#: the time profiles s(t) of a point-to-point motion
PROFILES = ("cubic", "quintic")
#: samples needed to interpolate the rates (a not-a-knot cubic spline has 4 coefficients per piece)
MIN_SPLINE_SAMPLES = 4
#: a normalized |det A| below this is a parallel singularity (the tolerance of ``track_forward``)
PARALLEL_TOL = 1e-3


class UnreachableMotionError(UnreachableError):
    """An orientation of a motion that no working mode reaches, with the time [s] of its sample.

    Attributes (besides those of :class:`~spm_pin.errors.UnreachableError`):
        time: the time of the first unreachable sample [s].
    """

    def __init__(self, time: float, orientation_deg: Sequence[float], leg: int, excess: float) -> None:
        super().__init__(orientation_deg, leg, excess)
        self.time = float(time)
        self.args = (f"at t = {self.time:.6g} s: {self.args[0]}",)


@dataclass(frozen=True)
class PointToPointMotion:
    """A rest-to-rest motion from one orientation to another along the geodesic of SO(3).

    Attributes:
        start: (phi, tilt, sigma) of the first orientation (Eq. 1) [rad].
        end: (phi, tilt, sigma) of the last orientation [rad].
        duration: [s] > 0.
        profile: ``"cubic"`` (zero velocity at both ends) or ``"quintic"`` (zero velocity and acceleration).
        samples: number of samples, both ends included (>= 2).
        external_moment: moment on the platform [N m], base frame.
    """

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    duration: float
    profile: str = "quintic"
    samples: int = 200
    external_moment: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not (self.duration > 0.0 and np.isfinite(self.duration)):
            raise ValueError(f"duration must be finite and > 0 s, got {self.duration!r}")
        if self.profile not in PROFILES:
            raise ValueError(f"profile must be one of {', '.join(PROFILES)}, got {self.profile!r}")
        if self.samples < 2:
            raise ValueError(f"a motion needs >= 2 samples, got {self.samples}")


@dataclass(frozen=True)
class SampledMotion:
    """Orientations given at sample times, optionally with the platform's angular velocity and acceleration.

    Attributes:
        t: (n,) times [s], strictly increasing.
        orientation: (n, 3) (phi, tilt, sigma) of Eq. 1 [rad] (any finite values; Eq. 1 defines Q).
        omega: (n, 3) angular velocity [rad/s], base frame, or None (then interpolated, :func:`spline_rates`).
        omega_dot: (n, 3) angular acceleration [rad/s^2], base frame; given exactly when ``omega`` is.
        source: where the samples come from (a file name), for messages.
    """

    t: Array
    orientation: Array
    omega: Array | None = None
    omega_dot: Array | None = None
    source: str = ""

    def __post_init__(self) -> None:
        n = len(self.t)
        if self.orientation.shape != (n, 3):
            raise ValueError(f"orientation must be ({n}, 3), got {self.orientation.shape}")
        if (self.omega is None) != (self.omega_dot is None):
            raise ValueError("give both omega and omega_dot, or neither")
        for name in ("omega", "omega_dot"):
            val = getattr(self, name)
            if val is not None and val.shape != (n, 3):
                raise ValueError(f"{name} must be ({n}, 3), got {val.shape}")
        if n < 2 or np.any(np.diff(self.t) <= 0.0):
            raise ValueError("a motion needs >= 2 samples with strictly increasing times")

    @property
    def has_rates(self) -> bool:
        """Whether the samples carry omega and omega_dot."""
        return self.omega is not None


def profile_values(profile: str, tau: ArrayLike, duration: float) -> tuple[Array, Array, Array]:
    """The rest-to-rest time profile s(t) in [0, 1] and its time derivatives.

    cubic: s = 3 tau^2 - 2 tau^3; quintic: s = 10 tau^3 - 15 tau^4 + 6 tau^5; tau = t / duration in [0, 1].
    tau: (n,) -> s [-], s_dot [1/s], s_ddot [1/s^2], each (n,).
    """
    x = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    T = float(duration)
    if profile == "cubic":
        s = x * x * (3.0 - 2.0 * x)
        sd = 6.0 * x * (1.0 - x) / T
        sdd = (6.0 - 12.0 * x) / T**2
    elif profile == "quintic":
        s = x**3 * (10.0 - 15.0 * x + 6.0 * x * x)
        sd = 30.0 * x * x * (1.0 - x) ** 2 / T
        sdd = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / T**2
    else:
        raise ValueError(f"profile must be one of {', '.join(PROFILES)}, got {profile!r}")
    return s, sd, sdd


def rotation_quaternions(Q: ArrayLike) -> Array:
    """Unit quaternions (w, x, y, z) of rotation matrices (Shepperd's method), w >= 0. (n, 3, 3) -> (n, 4)."""
    R = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    r00, r11, r22 = R[:, 0, 0], R[:, 1, 1], R[:, 2, 2]
    tr = r00 + r11 + r22
    case = np.argmax(np.stack([tr, r00, r11, r22], axis=-1), axis=-1)
    d21, d02, d10 = R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]
    s01, s02, s12 = R[:, 0, 1] + R[:, 1, 0], R[:, 0, 2] + R[:, 2, 0], R[:, 1, 2] + R[:, 2, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        k0 = 2.0 * np.sqrt(np.maximum(1.0 + tr, 0.0))
        k1 = 2.0 * np.sqrt(np.maximum(1.0 + r00 - r11 - r22, 0.0))
        k2 = 2.0 * np.sqrt(np.maximum(1.0 - r00 + r11 - r22, 0.0))
        k3 = 2.0 * np.sqrt(np.maximum(1.0 - r00 - r11 + r22, 0.0))
        cand = np.stack(
            [
                np.stack([k0 / 4.0, d21 / k0, d02 / k0, d10 / k0], axis=-1),
                np.stack([d21 / k1, k1 / 4.0, s01 / k1, s02 / k1], axis=-1),
                np.stack([d02 / k2, s01 / k2, k2 / 4.0, s12 / k2], axis=-1),
                np.stack([d10 / k3, s02 / k3, s12 / k3, k3 / 4.0], axis=-1),
            ]
        )  # (4 cases, n, 4)
    q = np.take_along_axis(cand, case[None, :, None], axis=0)[0]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[:, :1] < 0.0, -q, q)


def _rotation_vector(R: Array) -> Array:
    """The rotation vector k (axis * angle, angle in [0, pi]) of a rotation matrix: log(R) = skew(k). (3,)."""
    w, *v = rotation_quaternions(R)[0]
    vec = np.asarray(v)
    sin_half = float(np.linalg.norm(vec))
    if sin_half < 1e-300:
        return np.zeros(3)
    return 2.0 * np.arctan2(sin_half, w) * vec / sin_half


def geodesic_motion(
    R0: ArrayLike, R1: ArrayLike, t: ArrayLike, duration: float, profile: str
) -> tuple[Array, Array, Array]:
    """Rotations R(t) = R0 exp(s(t) K) from R0 to R1 along the geodesic, K = log(R0^T R1) = skew(k).

    With R_dot = R K s_dot the base-frame angular velocity is omega = s_dot R k = s_dot R0 k (exp(s K) k = k):
    a fixed axis, so omega_dot = s_ddot R0 k. The rotation angle |k| is in [0, pi]; for exactly pi (two
    geodesics) the axis is the one of :func:`rotation_quaternions`' quaternion.

    Args:
        R0, R1: (3, 3) first and last orientations.
        t: (n,) times [s] in [0, duration].
        duration: [s] > 0.
        profile: one of :data:`PROFILES`.

    Returns:
        Q (n, 3, 3), omega (n, 3) [rad/s], omega_dot (n, 3) [rad/s^2].
    """
    R0 = np.asarray(R0, dtype=float).reshape(3, 3)
    R1 = np.asarray(R1, dtype=float).reshape(3, 3)
    times = np.asarray(t, dtype=float).ravel()
    s, sd, sdd = profile_values(profile, times / duration, duration)
    k = _rotation_vector(R0.T @ R1)
    angle = float(np.linalg.norm(k))
    axis = k / angle if angle > 0.0 else np.array([0.0, 0.0, 1.0])
    Q = np.einsum("ij,njk->nik", R0, rodrigues_batch(axis, s * angle))
    axis_base = R0 @ k  # R0 k: the fixed rotation vector in the base frame
    return Q, sd[:, None] * axis_base, sdd[:, None] * axis_base


def _not_a_knot_derivatives(t: Array, y: Array) -> tuple[Array, Array]:
    """First and second derivatives at the knots of the not-a-knot cubic spline through (t, y).

    t: (n,) strictly increasing, n >= 4; y: (n, m) -> y' (n, m), y'' (n, m).

    Solves the tridiagonal system of the second derivatives M_i (continuity of y' at the interior knots, the
    third derivative continuous at t_1 and t_{n-2}) by the Thomas algorithm.
    """
    n = len(t)
    if n < MIN_SPLINE_SAMPLES:
        raise ValueError(f"a not-a-knot cubic spline needs >= {MIN_SPLINE_SAMPLES} samples, got {n}")
    h = np.diff(t)
    d = np.diff(y, axis=0) / h[:, None]
    rhs = 6.0 * (d[1:] - d[:-1])  # (n - 2, m): the equations of M_1 ... M_{n-2}
    sub = h[:-1].copy()
    diag = 2.0 * (h[:-1] + h[1:])
    sup = h[1:].copy()
    # not-a-knot: M_0 = ((h0 + h1) M_1 - h0 M_2) / h1,
    # M_{n-1} = ((h_{n-3} + h_{n-2}) M_{n-2} - h_{n-2} M_{n-3}) / h_{n-3}
    diag[0] += h[0] * (h[0] + h[1]) / h[1]
    sup[0] -= h[0] ** 2 / h[1]
    diag[-1] += h[-1] * (h[-2] + h[-1]) / h[-2]
    sub[-1] -= h[-1] ** 2 / h[-2]
    m = len(diag)
    c = np.empty(m)
    r = np.empty_like(rhs)
    c[0] = sup[0] / diag[0]
    r[0] = rhs[0] / diag[0]
    for i in range(1, m):
        den = diag[i] - sub[i] * c[i - 1]
        c[i] = sup[i] / den
        r[i] = (rhs[i] - sub[i] * r[i - 1]) / den
    inner = np.empty_like(rhs)
    inner[-1] = r[-1]
    for i in range(m - 2, -1, -1):
        inner[i] = r[i] - c[i] * inner[i + 1]
    M = np.empty_like(y)
    M[1:-1] = inner
    M[0] = ((h[0] + h[1]) * M[1] - h[0] * M[2]) / h[1]
    M[-1] = ((h[-2] + h[-1]) * M[-2] - h[-1] * M[-3]) / h[-2]
    dy = np.empty_like(y)
    dy[:-1] = d - h[:, None] * (2.0 * M[:-1] + M[1:]) / 6.0
    dy[-1] = d[-1] + h[-1] * (M[-2] + 2.0 * M[-1]) / 6.0
    return dy, M


def spline_rates(t: ArrayLike, Q: ArrayLike) -> tuple[Array, Array]:
    """Angular velocity and acceleration of sampled orientations by a cubic spline of their unit quaternions.

    The quaternions are made continuous (q_k . q_{k-1} >= 0: each step is taken the short way, < 180 deg) and
    their four components interpolated by a not-a-knot cubic spline p(t); q = p / |p| is the interpolated
    rotation (at the samples p is a unit quaternion). Then omega = 2 Im(q_dot q*) and
    omega_dot = 2 Im(q_ddot q*) (base frame; Im(q_dot q_dot*) = 0). Errors O(h^3) for omega and O(h^2) for
    omega_dot with h the sample spacing; no singularity at tilt 0.

    Args:
        t: (n,) times [s], strictly increasing, n >= :data:`MIN_SPLINE_SAMPLES`.
        Q: (n, 3, 3) orientations.

    Returns:
        omega (n, 3) [rad/s], omega_dot (n, 3) [rad/s^2].
    """
    times = np.asarray(t, dtype=float).ravel()
    q = rotation_quaternions(Q)
    if len(q) != len(times):
        raise ValueError(f"t and Q must have the same length, got {len(times)} and {len(q)}")
    dots = np.einsum("ni,ni->n", q[1:], q[:-1])
    flips = np.cumprod(np.where(dots < 0.0, -1.0, 1.0))
    q[1:] *= flips[:, None]
    p1, p2 = _not_a_knot_derivatives(times, q)
    # derivatives of q = p / |p| where |p| = 1, a = q . p':
    # q' = p' - a q, q'' = p'' - 2 a p' - q (|p'|^2 + q . p'' - 3 a^2)
    a = np.einsum("ni,ni->n", q, p1)[:, None]
    q1 = p1 - a * q
    q2 = (
        p2
        - 2.0 * a * p1
        - q * (np.einsum("ni,ni->n", p1, p1)[:, None] + np.einsum("ni,ni->n", q, p2)[:, None] - 3.0 * a**2)
    )
    w, v = q[:, :1], q[:, 1:]
    omega = 2.0 * (w * q1[:, 1:] - q1[:, :1] * v + np.cross(v, q1[:, 1:]))
    omega_dot = 2.0 * (w * q2[:, 1:] - q2[:, :1] * v + np.cross(v, q2[:, 1:]))
    return omega, omega_dot


def motion_trajectory(
    design: Design, t: ArrayLike, orientation: ArrayLike, Q: ArrayLike, omega: ArrayLike, omega_dot: ArrayLike
) -> Trajectory:
    """The trajectory of a platform motion: inputs by inverse kinematics in the design's working modes,
    theta_dot = J omega (Eq. 8) and theta_ddot from the differentiated Eq. 6 (``input_rates``).

    Args:
        t: (n,) times [s]; orientation: (n, 3) (phi, tilt, sigma) [rad], the angles reported with the motion;
        Q: (n, 3, 3) the orientations; omega: (n, 3) [rad/s]; omega_dot: (n, 3) [rad/s^2], base frame.

    Raises:
        UnreachableMotionError: some sample has no real inverse kinematics (the first one: time, orientation).
        SingularityError: a sample at a serial singularity (b_i = 0: unbounded input rate) or a parallel one
            (normalized |det A| < :data:`PARALLEL_TOL`).
    """
    times = np.asarray(t, dtype=float).ravel()
    ori = np.asarray(orientation, dtype=float).reshape(-1, 3)
    Qs = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    om = np.asarray(omega, dtype=float).reshape(-1, 3)
    omd = np.asarray(omega_dot, dtype=float).reshape(-1, 3)
    ik = inverse_kinematics(design, Qs)
    if not np.all(ik.reachable):
        k = int(np.argmin(ik.reachable))
        leg = int(np.argmax(ik.excess[k] > 0.0))
        raise UnreachableMotionError(times[k], np.degrees(ori[k]), leg + 1, float(ik.excess[k, leg]))
    u = u_axes(design)
    det_a = normalized_det_a(ik.v, ik.w)
    bad = np.abs(det_a) < PARALLEL_TOL
    if np.any(bad):
        k = int(np.argmax(bad))
        deg = ", ".join(f"{x:.3f}" for x in np.degrees(ori[k]))
        raise SingularityError(
            times[k], "parallel", f"normalized det A = {det_a[k]:.2e} at (phi, tilt, sigma) = ({deg}) deg"
        )
    _, b = jacobians(ik.v, ik.w, u)
    with np.errstate(divide="ignore", invalid="ignore"):
        theta_dot, theta_ddot = input_rates(ik.v, ik.w, om, omd, u)
    finite = np.all(np.isfinite(theta_dot), axis=-1) & np.all(np.isfinite(theta_ddot), axis=-1)
    bad = ~finite | np.any(b == 0.0, axis=-1)
    if np.any(bad):
        k = int(np.argmax(bad))
        leg = int(np.argmin(np.abs(b[k])))
        deg = ", ".join(f"{x:.3f}" for x in np.degrees(ori[k]))
        raise SingularityError(
            times[k], "serial", f"leg {leg + 1} has b = {b[k, leg]:.1e} at (phi, tilt, sigma) = ({deg}) deg"
        )
    theta_in = np.unwrap(ik.theta_in, axis=0) if len(times) > 1 else ik.theta_in
    return Trajectory(times, ori, Qs, om, omd, theta_in, theta_dot, theta_ddot)


def sampled_trajectory(design: Design, motion: SampledMotion) -> Trajectory:
    """The trajectory through sampled orientations; their rates given or interpolated (:func:`spline_rates`).

    Raises:
        ValueError: rates to interpolate from fewer than :data:`MIN_SPLINE_SAMPLES` samples.
        UnreachableMotionError, SingularityError: as :func:`motion_trajectory`.
    """
    ori = motion.orientation
    Q = orientation_matrix(ori[:, 0], ori[:, 1], ori[:, 2])
    if motion.omega is not None and motion.omega_dot is not None:
        omega, omega_dot = motion.omega, motion.omega_dot
    else:
        omega, omega_dot = spline_rates(motion.t, Q)
    return motion_trajectory(design, motion.t, ori, Q, omega, omega_dot)


def point_to_point_trajectory(design: Design, motion: PointToPointMotion) -> Trajectory:
    """The point-to-point motion (:func:`geodesic_motion`) at ``motion.samples`` uniform times over
    [0, duration]; the reported angles are those of Q (``orientation_angles``), phi and sigma unwrapped.

    Raises:
        UnreachableMotionError, SingularityError: as :func:`motion_trajectory`.
    """
    t = np.linspace(0.0, motion.duration, int(motion.samples))
    R0 = orientation_matrix(*motion.start)[0]
    R1 = orientation_matrix(*motion.end)[0]
    Q, omega, omega_dot = geodesic_motion(R0, R1, t, motion.duration, motion.profile)
    ori = orientation_angles(Q)
    ori[:, 0] = np.unwrap(ori[:, 0])
    ori[:, 2] = np.unwrap(ori[:, 2])
    return motion_trajectory(design, t, ori, Q, omega, omega_dot)


def user_trajectory(design: Design, motion: SampledMotion | PointToPointMotion) -> Trajectory:
    """The trajectory of a user-defined motion: :func:`sampled_trajectory` or
    :func:`point_to_point_trajectory`."""
    if isinstance(motion, PointToPointMotion):
        return point_to_point_trajectory(design, motion)
    return sampled_trajectory(design, motion)
