"""The closed-loop Pinocchio model of the SPM: the tree plus two CONTACT_6D loop closures.

The only module of spm_pin that calls Pinocchio's constraint API (pin 4.1).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..kinematics.ik import u_axes, v_axes, w_axes
from ..kinematics.rates import admissible_velocity_map, leg_accelerations_given_inputs, leg_rates_given_inputs
from .closure import ClosureResidual, closure_residual
from .tree import (
    JOINT_KINDS,
    TreeParameters,
    joint_angles,
    joint_name,
    platform_split_model,
    proximal_link,
    stub_inertia,
)

__all__ = ["DEFAULT_BAUMGARTE", "DEFAULT_PROXIMAL", "SpmModel"]

Array = NDArray[np.float64]


#: default Baumgarte gains (Kp [1/s^2], Kd [1/s]) and proximal settings of the closed-loop forward dynamics
DEFAULT_BAUMGARTE: tuple[float, float] = (400.0, 40.0)


DEFAULT_PROXIMAL: tuple[float, float, int] = (1e-12, 1e-8, 20)


class SpmModel:
    """The SPM as a Pinocchio tree plus two CONTACT_6D loop closures.

    Build once (:meth:`build` or :meth:`from_urdf`) and call :meth:`update` for a new design: it rewrites
    joint placements, joint axes, inertias, frame and constraint placements in place (a fraction of a ms).

    Attributes:
        design: the current design.
        model: the ``pin.Model`` (nq = nv = 9).
        data: a ``pin.Data`` of it (recreated by :meth:`update`).
        constraint_models: ``StdVec_RigidConstraintModel`` of the closures of legs 2 and 3.
        constraint_datas: their datas.
        joint_ids: (3, 3) joint ids [leg, kind].
        idx_q, idx_v: (3, 3) configuration / velocity indices [leg, kind].
        leg_major: whether both are 0..8 in order (nq = nv = 9): a state (n, 3 legs, 3 kinds) is then the
            tree's (n, 9) by a reshape.
        platform_joint: id of ``leg1_xi`` (carries the platform).
        platform_frame: frame id of ``platform``.
    """

    def __init__(self, model: pin.Model, design: Design) -> None:
        self.model = model
        self.design = design
        self.joint_ids = np.array(
            [[model.getJointId(joint_name(i, k)) for k in JOINT_KINDS] for i in range(3)], dtype=int
        )
        if np.any(self.joint_ids >= model.njoints):
            raise ValueError("the model lacks some of the joints leg{i}_{theta,psi,xi}")
        self.idx_q = np.array([[model.joints[int(j)].idx_q for j in row] for row in self.joint_ids], dtype=int)
        self.idx_v = np.array([[model.joints[int(j)].idx_v for j in row] for row in self.joint_ids], dtype=int)
        self.leg_major = bool(
            model.nq == model.nv == 9
            and np.array_equal(self.idx_q.ravel(), np.arange(9))
            and np.array_equal(self.idx_v.ravel(), np.arange(9))
        )
        self.actuated_v = self.idx_v[:, 0].copy()
        self.passive_v = np.setdiff1d(np.arange(model.nv), self.actuated_v)
        self.platform_joint = int(self.joint_ids[0, 2])
        self.platform_frame = model.getFrameId("platform")
        self.closure_frames = [
            (model.getFrameId(f"closure{i}_stub"), model.getFrameId(f"closure{i}_platform")) for i in (2, 3)
        ]
        self.constraint_models = pin.StdVec_RigidConstraintModel()
        for leg, (f_stub, f_plat) in zip((1, 2), self.closure_frames, strict=True):
            fs, fp = model.frames[f_stub], model.frames[f_plat]
            if fs.parentJoint != self.joint_ids[leg, 2] or fp.parentJoint != self.platform_joint:
                raise ValueError(f"closure frames of leg {leg + 1} are not on leg{leg + 1}_xi and the platform")
            cm = pin.RigidConstraintModel(
                pin.ContactType.CONTACT_6D,
                model,
                int(fs.parentJoint),
                fs.placement,
                int(fp.parentJoint),
                fp.placement,
                pin.ReferenceFrame.LOCAL,
            )
            cm.name = f"closure{leg + 1}"
            self.constraint_models.append(cm)
        self._baumgarte = DEFAULT_BAUMGARTE
        self._pool: pin.ModelPool | None = None
        # the parameters the model holds; None: unknown (a model from a URDF), every field written at the
        # first update
        self._params: TreeParameters | None = None
        self._refresh_datas()

    # ------------------------------------------------------------------ construction
    @classmethod
    def build(cls, design: Design) -> SpmModel:
        """Build the tree programmatically (``pin.Model.addJoint`` / ``appendBodyToJoint`` / ``addFrame``),
        then write its parameters by :meth:`update`: a model built for a design and one updated to it are the
        same to the last bit (so an evaluation does not depend on which design a process saw first)."""
        p = TreeParameters.of(design)
        model = pin.Model()
        model.name = "spm"
        model.addFrame(pin.Frame("base", 0, 0, pin.SE3.Identity(), pin.FrameType.BODY))
        for i in range(3):
            parent = 0
            for kind, placement, joint, body, child in (
                (
                    "theta",
                    p.theta_placement[i],
                    pin.JointModelRevoluteUnaligned(p.u_leg),
                    p.slider,
                    f"leg{i + 1}_{proximal_link(design)}",
                ),
                (
                    "psi",
                    pin.SE3.Identity(),
                    pin.JointModelRevoluteUnaligned(p.v0),
                    p.distal,
                    f"leg{i + 1}_distal",
                ),
                (
                    "xi",
                    p.xi_placement,
                    pin.JointModelRevoluteUnaligned(p.w_leg),
                    p.platform if i == 0 else stub_inertia(),
                    "platform" if i == 0 else f"leg{i + 1}_stub",
                ),
            ):
                name = joint_name(i, kind)
                jid = model.addJoint(parent, joint, placement, name)
                model.addJointFrame(jid)
                model.appendBodyToJoint(jid, body, pin.SE3.Identity())
                model.addBodyFrame(child, jid, pin.SE3.Identity(), -1)
                parent = jid
        plat = model.getJointId("leg1_xi")
        for k, i in enumerate((2, 3)):
            model.addFrame(
                pin.Frame(
                    f"closure{i}_platform",
                    plat,
                    model.getFrameId("platform"),
                    p.closure_platform[k],
                    pin.FrameType.OP_FRAME,
                )
            )
            stub = model.getJointId(f"leg{i}_xi")
            model.addFrame(
                pin.Frame(
                    f"closure{i}_stub",
                    stub,
                    model.getFrameId(f"leg{i}_stub"),
                    p.closure_stub,
                    pin.FrameType.OP_FRAME,
                )
            )
        spm = cls(model, design)
        # every parameter written again by update: adding a frame adds its (zero) inertia to its joint's,
        # which rounds the body's COM in the last bit, where update assigns it
        return spm.update(design)

    @classmethod
    def from_urdf(cls, design: Design) -> SpmModel:
        """Build the model from the URDF of ``spm_pin.urdf.urdf_string(design)`` (``pin.buildModelFromXML``).

        Raises:
            ImportError: while ``spm_pin.urdf`` does not exist.
        """
        from ..urdf import urdf_string  # deferred: xacro is slow to import

        model = pin.buildModelFromXML(urdf_string(design))
        return cls(model, design)

    def update(self, design: Design) -> SpmModel:
        """Rewrite the model in place for ``design`` (same tree): joint placements and axes, inertias, the
        closure frames and constraint placements, each only where it differs from the current design's;
        datas are recreated. Returns ``self``.

        Raises:
            ValueError: ``design`` is of the other architecture (its links have other names: build anew).
        """
        if design.architecture != self.design.architecture:
            raise ValueError(f"a {self.design.architecture} model cannot be updated to a {design.architecture} design")
        p, old = TreeParameters.of(design), self._params
        m = self.model
        first = old is None
        theta_axis = old is None or not np.array_equal(p.u_leg, old.u_leg)  # fixed for a coaxial SPM (-e_z)
        for i in range(3):
            jt, jp, jx = (int(j) for j in self.joint_ids[i])
            if first:  # design-independent: Rz(eta_i), the identity and the stubs' inertia
                m.jointPlacements[jt] = p.theta_placement[i]
                m.jointPlacements[jp] = pin.SE3.Identity()
                if i > 0:
                    m.inertias[jx] = stub_inertia()
            m.jointPlacements[jx] = p.xi_placement
            for jid, axis, changed in ((jt, p.u_leg, theta_axis), (jp, p.v0, True), (jx, p.w_leg, True)):
                if changed:
                    j_old = m.joints[jid]
                    new = pin.JointModelRevoluteUnaligned(axis)
                    new.setIndexes(jid, j_old.idx_q, j_old.idx_v)
                    m.joints[jid] = new
            m.inertias[jt] = p.slider
            m.inertias[jp] = p.distal
            if i == 0:
                m.inertias[jx] = p.platform
        for k, (f_stub, f_plat) in enumerate(self.closure_frames):
            m.frames[f_plat].placement = p.closure_platform[k]
            m.frames[f_stub].placement = p.closure_stub
            cm = self.constraint_models[k]
            cm.joint1_placement = p.closure_stub
            cm.joint2_placement = p.closure_platform[k]
        self.design = design
        self._params = p
        self._refresh_datas()
        return self

    def _refresh_datas(self) -> None:
        """A new ``data``; the constraint datas and the forward-dynamics copy are rebuilt when next used
        (an evaluation's inverse dynamics needs neither: :meth:`update` stays cheap)."""
        self.data = self.model.createData()
        self._constraint_datas: pin.StdVec_RigidConstraintData | None = None
        self._fd: tuple[pin.Model, pin.Data, pin.StdVec_RigidConstraintData] | None = None
        self._pool = None

    @property
    def constraint_datas(self) -> pin.StdVec_RigidConstraintData:
        """The datas of :attr:`constraint_models` on :attr:`model` (built on first use after an update)."""
        if self._constraint_datas is None:
            kp, kd = self._baumgarte
            for cm in self.constraint_models:
                cm.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(kp, kd))
            datas = pin.StdVec_RigidConstraintData()
            for cm in self.constraint_models:
                datas.append(cm.createData())
            pin.initConstraintDynamics(self.model, self.data, self.constraint_models, datas)
            self._constraint_datas = datas
        return self._constraint_datas

    def _forward_dynamics_model(self) -> tuple[pin.Model, pin.Data, pin.StdVec_RigidConstraintData]:
        if self._fd is None:
            _ = self.constraint_datas  # sets the Baumgarte gains of the constraint models
            fd_model = platform_split_model(self.model, self.platform_joint, self.joint_ids[1:, 2])
            fd_data = fd_model.createData()
            fd_datas = pin.StdVec_RigidConstraintData()
            for cm in self.constraint_models:
                fd_datas.append(cm.createData())
            pin.initConstraintDynamics(fd_model, fd_data, self.constraint_models, fd_datas)
            self._fd = (fd_model, fd_data, fd_datas)
        return self._fd

    @property
    def fd_model(self) -> pin.Model:
        """The forward-dynamics copy of :attr:`model` (platform inertia split over the platform and the two
        stubs; see :meth:`_forward_dynamics_model`)."""
        return self._forward_dynamics_model()[0]

    @property
    def fd_data(self) -> pin.Data:
        """The data of :attr:`fd_model` (``lambda_c``: the multipliers after :meth:`forward_dynamics`)."""
        return self._forward_dynamics_model()[1]

    @property
    def fd_constraint_datas(self) -> pin.StdVec_RigidConstraintData:
        """The constraint datas of :attr:`fd_model`."""
        return self._forward_dynamics_model()[2]

    def set_baumgarte(self, kp: float, kd: float) -> None:
        """Baumgarte gains of the closures (Kp [1/s^2], Kd [1/s]) used by :meth:`forward_dynamics`."""
        self._baumgarte = (float(kp), float(kd))
        self._refresh_datas()

    def pool(self, size: int = 2) -> pin.ModelPool:
        """A ``pin.ModelPool`` of the model (rebuilt after :meth:`update`) with at least ``size`` datas."""
        if self._pool is None or self._pool.size() < size:
            self._pool = pin.ModelPool(self.model, size)
        return self._pool

    # ------------------------------------------------------------------ mechanism state -> (q, v, a)
    def _legs(self, Q: Array, theta_in: Array) -> tuple[Array, Array]:
        return v_axes(self.design, theta_in), w_axes(self.design, Q)

    def _scatter(self, per_leg: Array) -> Array:
        """(n, 3 legs, 3 joints) -> (n, nv), by joint index."""
        out = np.zeros((per_leg.shape[0], self.model.nv))
        out[:, self.idx_v] = per_leg
        return out

    def joint_angles(self, Q: ArrayLike, theta_in: ArrayLike) -> Array:
        """Joint angles (n, 3 legs, 3 joints) [rad] of states (:func:`spm_pin.model.joint_angles`)."""
        return joint_angles(self.design, Q, theta_in)

    def configuration(self, Q: ArrayLike, theta_in: ArrayLike) -> Array:
        """Pinocchio configurations of mechanism states. Q: (n, 3, 3); theta_in: (n, 3) [rad] -> (n, nq)."""
        ang = self.joint_angles(Q, theta_in)
        q = np.zeros((ang.shape[0], self.model.nq))
        q[:, self.idx_q] = ang
        return q

    def velocity(self, Q: ArrayLike, theta_in: ArrayLike, omega: ArrayLike, theta_dot: ArrayLike) -> Array:
        """Pinocchio joint velocities (n, nv) [rad/s] from omega (n, 3) and theta_dot (n, 3) (Eq. 13)."""
        v, w = self._legs(np.asarray(Q).reshape(-1, 3, 3), np.asarray(theta_in).reshape(-1, 3))
        rates = leg_rates_given_inputs(
            v,
            w,
            np.asarray(omega, float).reshape(-1, 3),
            np.asarray(theta_dot, float).reshape(-1, 3),
            u_axes(self.design),
        )
        return self._scatter(rates)

    def acceleration(
        self,
        Q: ArrayLike,
        theta_in: ArrayLike,
        omega: ArrayLike,
        omega_dot: ArrayLike,
        theta_dot: ArrayLike,
        theta_ddot: ArrayLike,
    ) -> Array:
        """Pinocchio joint accelerations (n, nv) [rad/s^2] (differentiated Eq. 13)."""
        Q = np.asarray(Q, float).reshape(-1, 3, 3)
        v, w = self._legs(Q, np.asarray(theta_in).reshape(-1, 3))
        om = np.asarray(omega, float).reshape(-1, 3)
        u = u_axes(self.design)
        rates = leg_rates_given_inputs(v, w, om, np.asarray(theta_dot, float).reshape(-1, 3), u)
        acc = leg_accelerations_given_inputs(
            v,
            w,
            om,
            np.asarray(omega_dot, float).reshape(-1, 3),
            rates,
            np.asarray(theta_ddot, float).reshape(-1, 3),
            u,
        )
        return self._scatter(acc)

    def admissible_map(self, Q: ArrayLike, theta_in: ArrayLike) -> Array:
        """G (n, nv, 3): all joint rates = G theta_dot on the constraint manifold (null space of J_c)."""
        v, w = self._legs(np.asarray(Q, float).reshape(-1, 3, 3), np.asarray(theta_in, float).reshape(-1, 3))
        rates, _ = admissible_velocity_map(v, w, u_axes(self.design))
        G = np.zeros((v.shape[0], self.model.nv, 3))
        G[:, self.idx_v, :] = rates
        return G

    def state_from_q(self, q: ArrayLike) -> tuple[Array, Array]:
        """Platform orientation Q (3, 3) and inputs theta_in (3,) of a configuration q (leg 1's FK)."""
        q = np.asarray(q, dtype=float)
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.platform_frame].rotation.copy(), q[self.idx_q[:, 0]].copy()

    # ------------------------------------------------------------------ constraints
    def constraint_jacobian(self, q: ArrayLike) -> Array:
        """The closures' Jacobian J_c (12, nv) at q (LOCAL, CONTACT_6D rows: 6 per closed leg)."""
        q = np.asarray(q, dtype=float)
        pin.forwardKinematics(self.model, self.data, q)
        pin.computeJointJacobians(self.model, self.data, q)
        for cm, cd in zip(self.constraint_models, self.constraint_datas, strict=True):
            cm.calc(self.model, self.data, cd)
        return pin.getConstraintsJacobian(self.model, self.data, self.constraint_models, self.constraint_datas)

    def closure_residual(self, q: ArrayLike) -> ClosureResidual:
        """Distance and relative rotation angle between the closure frames for configurations (n, nq)."""
        return closure_residual(self.model, self.data, self.closure_frames, q)

    def forward_dynamics(
        self,
        q: ArrayLike,
        v: ArrayLike,
        tau: ArrayLike,
        proximal: tuple[float, float, int] = DEFAULT_PROXIMAL,
    ) -> Array:
        """Closed-loop joint accelerations (nv,) [rad/s^2] for joint torques tau (nv,)
        (``constraintDynamics``).

        The closure rows are redundant, so the proximal settings need mu > 0 (docs/model.md, 'Forward
        dynamics'); the Baumgarte gains of :meth:`set_baumgarte` stabilise the drift. Runs on :attr:`fd_model`
        (platform inertia split over the platform and the two stubs, see :meth:`_refresh_datas`); multipliers
        in ``self.fd_data.lambda_c``.
        """
        prox = pin.ProximalSettings(proximal[0], proximal[1], int(proximal[2]))
        return pin.constraintDynamics(
            self.fd_model,
            self.fd_data,
            np.asarray(q, float),
            np.asarray(v, float),
            np.asarray(tau, float),
            self.constraint_models,
            self.fd_constraint_datas,
            prox,
        ).copy()
