r"""Hand-derived, closed-form dynamics of planar brachiation robots: the test oracle.

This module is the independent reference against which the Pinocchio model
(``brachio.robot``) is tested. Its value is its independence: it imports numpy and
brachio's plain-data modules only, never Pinocchio nor any URDF parser, and every
equation below is derived by hand with the Lagrange method.

Both robots have the dynamics of eq. (1) of the paper,

.. math::

    M(\theta)\ddot\theta + V(\theta,\dot\theta)\dot\theta + G(\theta)
        = B\tau - F_v\dot\theta,

with :math:`\theta` in [rad], :math:`\dot\theta` in [rad/s], :math:`M` in [kg·m²],
:math:`V\dot\theta`, :math:`G`, :math:`B\tau` and :math:`F_v\dot\theta` in [N·m].

The robots' geometry (the hub with children, the positions of the centres of mass and
their Jacobians) is :mod:`brachio.analytic_kinematics`; this module adds the dynamics.

Kinetic energy. :math:`\dot p_{cj} = \dot q_0 R(\varphi_0)Sa + \dot\varphi_j
R(\varphi_j)Sc_j`, hence :math:`|\dot p_{cj}|^2 = |a|^2\dot q_0^2 + |c_j|^2
\dot\varphi_j^2 + 2\dot q_0\dot\varphi_j\,a^\top R(q_j)c_j`. With the inertias about
the joints :math:`J_0 = I_0 + m_0|c_0|^2`, :math:`J_j = I_j + m_j|c_j|^2` and the
coupling

.. math::

    k_j(q_j) = m_j\,a^\top R(q_j)\,c_j = \alpha_j\cos q_j - \beta_j\sin q_j, \qquad
    \alpha_j = m_j\,a\cdot c_j,\quad \beta_j = m_j\,(a_x c_{jy} - a_y c_{jx}) \;[kg·m^2],

.. math::

    T = \tfrac12 J_0\dot q_0^2 + \sum_j \Big[\tfrac12 m_j|a|^2\dot q_0^2
        + \tfrac12 J_j(\dot q_0+\dot q_j)^2 + k_j\,\dot q_0(\dot q_0+\dot q_j)\Big]
      = \tfrac12\dot q^\top M(q)\dot q .

Mass matrix (symmetric, positive definite as :math:`T > 0` for :math:`\dot q \ne 0`):

.. math::

    M_{00} = J_0 + \sum_j \big(m_j|a|^2 + J_j + 2k_j\big), \quad
    M_{0j} = M_{j0} = J_j + k_j, \quad M_{jj} = J_j, \quad M_{jl} = 0\ (j \ne l).

Coriolis and centrifugal terms. Only :math:`M_{00}` and :math:`M_{0j}` depend on
:math:`q`, through :math:`k_j' = dk_j/dq_j = -\alpha_j\sin q_j - \beta_j\cos q_j`. The
Christoffel symbols :math:`\Gamma_{ijk} = \tfrac12(\partial_k M_{ij} + \partial_j M_{ik}
- \partial_i M_{jk})` give :math:`V_{ij} = \sum_k\Gamma_{ijk}\dot q_k`:

.. math::

    V_{00} = \sum_j k_j'\dot q_j, \quad V_{0j} = k_j'(\dot q_0+\dot q_j), \quad
    V_{j0} = -k_j'\dot q_0, \quad V_{jl} = 0,

so :math:`(V\dot q)_0 = \sum_j k_j'(2\dot q_0\dot q_j + \dot q_j^2)` and
:math:`(V\dot q)_j = -k_j'\dot q_0^2`, and :math:`\dot M - 2V` is skew-symmetric.

Gravity. With the gravity acceleration vector :math:`g` [m/s²] in the plane, the
potential energy is :math:`U = -\sum_i m_i\,g\cdot p_{ci}` (zero where
:math:`g\cdot p = 0`, i.e. on the line :math:`y = 0` for :math:`g = (0, -g)`) and
:math:`G = \partial U/\partial q`:

.. math::

    G_j = -m_j\,g\cdot R(\varphi_j)Sc_j, \qquad
    G_0 = -g\cdot\Big(m_0R(\varphi_0)Sc_0 + \big(\textstyle\sum_j m_j\big)R(\varphi_0)Sa
          \Big) + \sum_j G_j .

Friction :math:`F_v\dot q = \operatorname{diag}(b)\,\dot q`, and the input matrix
:math:`B = \begin{pmatrix}0\\ I_n\end{pmatrix}`: joint 1 is passive, the child joints
are actuated.

The energies are *not* computed from :math:`M`: :meth:`kinetic_energy` sums
:math:`\tfrac12 m_i|\dot p_{ci}|^2 + \tfrac12 I_i\dot\varphi_i^2` over the links, from
their COM Jacobians, so that the tests can check :math:`M`, :math:`V` and :math:`G`
against finite differences of the Lagrangian :math:`L = T - U`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .analytic_kinematics import _S, FloatArray, _HubGeometry, _HubKinematics, _vector, rotation
from .exceptions import ParamsError
from .params import RobotParams


class _HubModel(_HubKinematics):
    r"""Closed-form Lagrangian dynamics of a hub link with children (module docstring)."""

    # Dynamics ------------------------------------------------------------------------

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        r"""Joint-space inertia matrix :math:`M(q)` [kg·m²], (nv, nv), symmetric.

        :math:`M_{00} = J_0 + \sum_j(m_j|a|^2 + J_j + 2k_j)`,
        :math:`M_{0j} = J_j + k_j`, :math:`M_{jj} = J_j`, with
        :math:`k_j = \alpha_j\cos q_j - \beta_j\sin q_j`.
        """
        q = self._q(q)
        g = self._geometry
        J = g.joint_inertias
        alpha, beta = g.couplings
        k = alpha * np.cos(q) - beta * np.sin(q)  # k[0] = 0
        M = np.diag(J)
        M[0, 1:] = M[1:, 0] = J[1:] + k[1:]
        M[0, 0] = J[0] + np.sum(g.masses[1:] * (g.hinge @ g.hinge) + J[1:] + 2.0 * k[1:])
        return M

    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        r"""Christoffel-symbol Coriolis matrix :math:`V(q,\dot q)` [kg·m²/s], (nv, nv).

        :math:`V_{00} = \sum_j k_j'\dot q_j`, :math:`V_{0j} = k_j'(\dot q_0 + \dot q_j)`,
        :math:`V_{j0} = -k_j'\dot q_0`, other entries zero, with
        :math:`k_j' = -\alpha_j\sin q_j - \beta_j\cos q_j`;
        :math:`\dot M - 2V` is skew-symmetric.
        """
        q, v = self._q(q), self._v(v)
        alpha, beta = self._geometry.couplings
        dk = -alpha * np.sin(q) - beta * np.cos(q)  # dk[0] = 0
        V = np.zeros((self.nv, self.nv))
        V[0, 0] = dk[1:] @ v[1:]
        V[0, 1:] = dk[1:] * (v[0] + v[1:])
        V[1:, 0] = -dk[1:] * v[0]
        return V

    def coriolis(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        r"""Coriolis and centrifugal torques :math:`V(q,\dot q)\dot q` [N·m], (nv,).

        :math:`(V\dot q)_0 = \sum_j k_j'(2\dot q_0\dot q_j + \dot q_j^2)`,
        :math:`(V\dot q)_j = -k_j'\dot q_0^2`.
        """
        return self.coriolis_matrix(q, v) @ self._v(v)

    def gravity(self, q: ArrayLike) -> FloatArray:
        r"""Gravity torques :math:`G(q) = \partial U/\partial q` [N·m], (nv,).

        :math:`G_j = -m_j\,g\cdot R(\varphi_j)Sc_j` and
        :math:`G_0 = -g\cdot(m_0R(\varphi_0)Sc_0 + \sum_j m_j R(\varphi_0)Sa) + \sum_j G_j`,
        i.e. :math:`G = -\sum_i m_i J_{ci}^\top g` written out.
        """
        g = self._geometry
        phi = self.link_angles(q)
        arms = np.array([rotation(p) @ _S @ c for p, c in zip(phi, g.coms)])
        G = -g.masses * (arms @ g.gravity)
        shoulder_arm = rotation(phi[0]) @ _S @ g.hinge
        G[0] = G.sum() - g.masses[1:].sum() * (g.gravity @ shoulder_arm)
        return G

    def friction(self, v: ArrayLike) -> FloatArray:
        r"""Viscous friction torques :math:`F_v\dot q = \operatorname{diag}(b)\dot q`
        [N·m], (nv,)."""
        return self._geometry.damping * self._v(v)

    def nonlinear_effects(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        r""":math:`V(q,\dot q)\dot q + G(q)` [N·m], (nv,) (no friction), the quantity
        Pinocchio calls ``nonLinearEffects``."""
        return self.coriolis(q, v) + self.gravity(q)

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, u: ArrayLike) -> FloatArray:
        r"""Joint accelerations [rad/s²] of eq. (1), (nv,):

        .. math::

            \ddot q = M(q)^{-1}\big(Bu - V(q,\dot q)\dot q - G(q) - F_v\dot q\big).

        Args:
            q: Joint angles [rad], (nq,).
            v: Joint velocities [rad/s], (nv,).
            u: Torques of the actuated joints [N·m], (nu,).
        """
        rhs = self.B @ self._u(u) - self.nonlinear_effects(q, v) - self.friction(v)
        return np.linalg.solve(self.mass_matrix(q), rhs)

    # Energies ------------------------------------------------------------------------

    def kinetic_energy(self, q: ArrayLike, v: ArrayLike) -> float:
        r"""Kinetic energy [J], :math:`T = \sum_i \tfrac12 m_i|J_{ci}\dot q|^2 +
        \tfrac12 I_i(A_i\dot q)^2`, from the link velocities (not from :math:`M`)."""
        g = self._geometry
        v = self._v(v)
        com_velocities = self.com_jacobians(q) @ v
        omega = self.angle_jacobian() @ v
        return 0.5 * float(
            g.masses @ np.sum(com_velocities**2, axis=1) + g.inertias @ omega**2
        )

    def potential_energy(self, q: ArrayLike) -> float:
        r"""Gravitational potential energy [J], :math:`U = -\sum_i m_i\,g\cdot p_{ci}`,
        zero when every COM is on the line :math:`g\cdot p = 0` (:math:`y = 0`)."""
        g = self._geometry
        return -float(g.masses @ (self.com_positions(q) @ g.gravity))

    def energy(self, q: ArrayLike, v: ArrayLike) -> float:
        """Total mechanical energy :math:`T + U` [J]."""
        return self.kinetic_energy(q, v) + self.potential_energy(q)


class BranchedThreeLink(_HubModel):
    r"""The branched 3-link brachiation robot of ``docs/design.md``, in closed form.

    Link 1 (support arm) hangs from the grip at the origin; link 2 (swing arm) and
    link 3 (body) both hinge at the shoulder :math:`s = l_1(\cos\theta_1,
    \sin\theta_1)`. Angles: :math:`\theta_1` absolute, CCW from +x; :math:`\theta_2,
    \theta_3` relative to link 1, so :math:`\varphi_2 = \theta_1+\theta_2`,
    :math:`\varphi_3 = \theta_1+\theta_3`. Gravity :math:`g` acts along −y.

    This is the hub model of the module docstring with :math:`a = (l_1, 0)`, every COM
    on its link line, :math:`c_i \to (c_i, 0)`, hence :math:`\beta_j = 0` and
    :math:`k_j = m_j l_1 c_j\cos\theta_j`. With :math:`J_i = I_i + m_ic_i^2`:

    .. math::

        M = \begin{pmatrix}
            J_1 + (m_2+m_3)l_1^2 + J_2 + J_3 + 2k_2 + 2k_3 & J_2 + k_2 & J_3 + k_3\\
            J_2 + k_2 & J_2 & 0\\
            J_3 + k_3 & 0 & J_3 \end{pmatrix},

    .. math::

        V\dot\theta = \begin{pmatrix}
            -m_2l_1c_2\sin\theta_2(2\dot\theta_1\dot\theta_2 + \dot\theta_2^2)
            - m_3l_1c_3\sin\theta_3(2\dot\theta_1\dot\theta_3 + \dot\theta_3^2)\\
            m_2l_1c_2\sin\theta_2\,\dot\theta_1^2\\
            m_3l_1c_3\sin\theta_3\,\dot\theta_1^2 \end{pmatrix},
        \quad
        G = g\begin{pmatrix}
            (m_1c_1 + (m_2+m_3)l_1)\cos\theta_1 + m_2c_2\cos\varphi_2 + m_3c_3\cos\varphi_3\\
            m_2c_2\cos\varphi_2\\
            m_3c_3\cos\varphi_3 \end{pmatrix}.

    Attributes:
        params: The robot parameters.
        B: Input selection matrix (3, 2) of eq. (4), u = (τ2, τ3).
        nq, nv, nu: 3, 3, 2.
    """

    nq = 3
    nv = 3
    nu = 2

    def __init__(self, params: RobotParams | None = None) -> None:
        """Build the model from ``params`` (Table 1 of the paper if None)."""
        self.params = RobotParams.paper() if params is None else params
        links = self.params.links
        self._set_geometry(
            _HubGeometry(
                base=np.zeros(2),
                hinge=np.array([links[0].length, 0.0]),
                masses=np.array([link.mass for link in links]),
                coms=np.array([[link.com, 0.0] for link in links]),
                inertias=np.array([link.inertia for link in links]),
                damping=np.array([link.damping for link in links]),
                gravity=np.array([0.0, -self.params.gravity]),
                tip_link=1,
                tip=np.array([links[1].length, 0.0]),
            )
        )

    def __repr__(self) -> str:
        return f"BranchedThreeLink({self.params!r})"


def _pair(name: str, value: ArrayLike) -> tuple[float, float]:
    """Return ``value`` as a tuple of two finite floats, or raise a ParamsError."""
    array = _vector(name, value, 2)
    if not np.all(np.isfinite(array)):
        raise ParamsError(name, value, "must be finite")
    return (float(array[0]), float(array[1]))


@dataclass(frozen=True)
class TwoLink(_HubModel):
    r"""Fukuda's two-link brachiator (an acrobot) with general planar parameters.

    Link 1 hinges at ``base`` by the passive joint 1 and its frame is rotated by
    :math:`q_1`; link 2 hinges at joint 2, at ``joint_offset`` :math:`a` in the link-1
    frame, and its frame is rotated by :math:`q_1 + q_2`. Centres of mass may lie off
    the link lines. This is the hub model of the module docstring with one child:

    .. math::

        M = \begin{pmatrix} J_1 + m_2|a|^2 + J_2 + 2k & J_2 + k\\ J_2 + k & J_2
            \end{pmatrix},\quad
        V\dot q = \begin{pmatrix} k'(2\dot q_1\dot q_2 + \dot q_2^2)\\ -k'\dot q_1^2
            \end{pmatrix},

    with :math:`k = m_2\,a^\top R(q_2)c_2`, :math:`k' = dk/dq_2`, and
    :math:`G_2 = -m_2\,g\cdot R(q_1+q_2)Sc_2`,
    :math:`G_1 = G_2 - g\cdot R(q_1)S(m_1c_1 + m_2a)`. Only joint 2 is actuated:
    :math:`B = (0, 1)^\top`.

    All vectors are planar, in the plane basis :math:`(e_1, e_2)`; angles are CCW and
    zero in the reference configuration.

    Attributes:
        mass: :math:`(m_1, m_2)` [kg], > 0.
        com: COM of each link in its own frame, :math:`(c_1, c_2)` [m].
        inertia: :math:`(I_1, I_2)` about each COM, about the joint axis [kg·m²], ≥ 0.
        joint_offset: Position :math:`a` of joint 2 in the link-1 frame [m].
        tip: End effector point :math:`t` in the link-2 frame [m].
        damping: Viscous friction :math:`(b_1, b_2)` of the joints [N·m·s/rad], ≥ 0.
        gravity_vector: Gravity acceleration vector :math:`g` in the plane [m/s²]. (Not
            named ``gravity``, which is the method giving :math:`G(q)`.)
        base: Position :math:`p_0` of joint 1 in the plane [m].
    """

    mass: tuple[float, float]
    com: tuple[tuple[float, float], tuple[float, float]]
    inertia: tuple[float, float]
    joint_offset: tuple[float, float]
    tip: tuple[float, float]
    damping: tuple[float, float] = (0.0, 0.0)
    gravity_vector: tuple[float, float] = (0.0, -9.81)
    base: tuple[float, float] = (0.0, 0.0)

    nq: ClassVar[int] = 2
    nv: ClassVar[int] = 2
    nu: ClassVar[int] = 1

    def __post_init__(self) -> None:
        com = np.asarray(self.com, dtype=float)
        if com.shape != (2, 2):
            raise ParamsError("com", self.com, "must be two planar points ((x, y), (x, y))")
        values = {
            "mass": _pair("mass", self.mass),
            "com": (_pair("com[0]", com[0]), _pair("com[1]", com[1])),
            "inertia": _pair("inertia", self.inertia),
            "joint_offset": _pair("joint_offset", self.joint_offset),
            "tip": _pair("tip", self.tip),
            "damping": _pair("damping", self.damping),
            "gravity_vector": _pair("gravity_vector", self.gravity_vector),
            "base": _pair("base", self.base),
        }
        if min(values["mass"]) <= 0.0:
            raise ParamsError("mass", self.mass, "must be > 0 [kg]")
        if min(values["inertia"]) < 0.0:
            raise ParamsError("inertia", self.inertia, "must be >= 0 [kg·m²]")
        if min(values["damping"]) < 0.0:
            raise ParamsError("damping", self.damping, "must be >= 0 [N·m·s/rad]")
        for name, value in values.items():
            object.__setattr__(self, name, value)
        self._set_geometry(
            _HubGeometry(
                base=np.array(self.base),
                hinge=np.array(self.joint_offset),
                masses=np.array(self.mass),
                coms=np.array(self.com),
                inertias=np.array(self.inertia),
                damping=np.array(self.damping),
                gravity=np.array(self.gravity_vector),
                tip_link=1,
                tip=np.array(self.tip),
            )
        )
