r"""Hand-derived kinematics of planar brachiation robots (the test oracle's geometry, no Pinocchio).

The positions, angles and Jacobians of :mod:`brachio.analytic`'s robots, derived by
hand; like it, this module imports numpy and brachio's plain-data modules only.

Common structure: a hub with children
-------------------------------------
Both robots are a *hub* link (link 1, hinged at the base point :math:`p_0` by the
passive joint 1) carrying :math:`n` *child* links that all hinge at the same point
:math:`a` of the hub (the shoulder). The branched 3-link robot has two children (swing
arm and body), Fukuda's two-link brachiator one. One derivation serves both.

Notation. :math:`R(\varphi)` is the CCW rotation of the plane,
:math:`S = R(\pi/2) = \begin{pmatrix}0&-1\\1&0\end{pmatrix}`, so that
:math:`\tfrac{d}{dt}R(\varphi)x = \dot\varphi\,R(\varphi)Sx`; :math:`R` and :math:`S`
commute and :math:`S^\top S = 1`. Generalised coordinates :math:`q_0` (absolute angle
of the hub) and :math:`q_j`, :math:`j = 1..n` (angle of child :math:`j` relative to the
hub); absolute angles :math:`\varphi_0 = q_0`, :math:`\varphi_j = q_0 + q_j`. Indices
here start at 0 for the hub: :math:`q_0` is the paper's :math:`\theta_1`, :math:`q_j` its
:math:`\theta_{j+1}`. The hub
has mass :math:`m_0`, COM :math:`c_0` in its frame and inertia :math:`I_0` about its COM;
child :math:`j` has :math:`m_j, c_j, I_j` in its own frame, hinged at :math:`a` (hub
frame). Positions [m] of the centres of mass:

.. math::

    p_{c0} = p_0 + R(\varphi_0)c_0, \qquad
    p_{cj} = p_0 + R(\varphi_0)a + R(\varphi_j)c_j .
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import ParamsError

FloatArray = NDArray[np.float64]

_S = np.array([[0.0, -1.0], [1.0, 0.0]])
"""The rotation by +π/2, :math:`S`, such that d/dφ R(φ) = R(φ) S."""


def rotation(angle: float) -> FloatArray:
    r"""Return the 2×2 counter-clockwise rotation matrix :math:`R(\varphi)`.

    Args:
        angle: Rotation angle :math:`\varphi` in [rad].

    Returns:
        :math:`\begin{pmatrix}\cos\varphi&-\sin\varphi\\ \sin\varphi&\cos\varphi
        \end{pmatrix}`.
    """
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def _vector(name: str, value: ArrayLike, size: int) -> FloatArray:
    """Return ``value`` as a float vector of length ``size``, or raise a ParamsError."""
    array = np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise ParamsError(name, value, f"must be a vector of length {size}")
    return array


@dataclass(frozen=True)
class _HubGeometry:
    """Geometry and inertia of a hub link carrying children hinged at one hub point.

    All vectors are planar; lengths in [m], masses in [kg], inertias in [kg·m²] about
    the COM, damping in [N·m·s/rad], gravity in [m/s²]. Index 0 is the hub; index
    ``j >= 1`` is child ``j``. See :mod:`brachio.analytic` for the derivation.
    """

    base: FloatArray  # (2,) joint 1 position
    hinge: FloatArray  # (2,) child joints position in the hub frame, a
    masses: FloatArray  # (n_links,)
    coms: FloatArray  # (n_links, 2) COM of each link in its own frame
    inertias: FloatArray  # (n_links,) about the COM
    damping: FloatArray  # (n_links,) one per joint
    gravity: FloatArray  # (2,) gravity acceleration vector
    tip_link: int  # index (>= 1) of the child carrying the end effector
    tip: FloatArray  # (2,) end effector in the frame of link tip_link

    @property
    def n_links(self) -> int:
        return len(self.masses)

    @property
    def joint_inertias(self) -> FloatArray:
        """:math:`J_i = I_i + m_i|c_i|^2` [kg·m²], inertia of each link about its joint."""
        return self.inertias + self.masses * np.sum(self.coms**2, axis=1)

    @property
    def couplings(self) -> tuple[FloatArray, FloatArray]:
        r""":math:`(\alpha_j, \beta_j)` [kg·m²] of the children, with a zero for the hub."""
        c = self.coms
        a = self.hinge
        alpha = self.masses * (a[0] * c[:, 0] + a[1] * c[:, 1])
        beta = self.masses * (a[0] * c[:, 1] - a[1] * c[:, 0])
        alpha[0] = beta[0] = 0.0
        return alpha, beta


class _HubKinematics:
    r"""Closed-form kinematics of a hub link with children (module docstring); :class:`brachio.analytic._HubModel` adds the dynamics.

    Subclasses set ``nq``, ``nv``, ``nu`` and call :meth:`_set_geometry` once.
    """

    nq: int
    nv: int
    nu: int
    _geometry: _HubGeometry

    def _set_geometry(self, geometry: _HubGeometry) -> None:
        """Store the geometry; works on frozen dataclasses too."""
        assert geometry.n_links == self.nv == self.nq == self.nu + 1
        object.__setattr__(self, "_geometry", geometry)

    # Checks --------------------------------------------------------------------------

    def _q(self, q: ArrayLike) -> FloatArray:
        return _vector("q", q, self.nq)

    def _v(self, v: ArrayLike) -> FloatArray:
        return _vector("v", v, self.nv)

    def _u(self, u: ArrayLike) -> FloatArray:
        return _vector("u", u, self.nu)

    # Parameters ----------------------------------------------------------------------

    @property
    def link_masses(self) -> FloatArray:
        """Masses :math:`m_i` [kg] of the links, hub first, (nv,)."""
        return self._geometry.masses.copy()

    @property
    def link_inertias(self) -> FloatArray:
        """Inertias :math:`I_i` [kg·m²] of the links about their COMs, (nv,)."""
        return self._geometry.inertias.copy()

    @property
    def joint_damping(self) -> FloatArray:
        """Viscous friction coefficients :math:`b_i` [N·m·s/rad] of the joints, (nv,)."""
        return self._geometry.damping.copy()

    @property
    def gravity_acceleration(self) -> FloatArray:
        """Gravity acceleration vector :math:`g` in the plane [m/s²], (2,)."""
        return self._geometry.gravity.copy()

    # Kinematics ----------------------------------------------------------------------

    @property
    def B(self) -> FloatArray:
        r"""Input selection matrix :math:`B = \begin{pmatrix}0\\ I\end{pmatrix}`,
        shape (nv, nu): joint 1 is passive (eq. 4 of the paper)."""
        return np.vstack([np.zeros((1, self.nu)), np.eye(self.nu)])

    def link_angles(self, q: ArrayLike) -> FloatArray:
        r"""Absolute angles :math:`\varphi_0 = q_0,\ \varphi_j = q_0 + q_j` [rad], (nq,)."""
        q = self._q(q)
        return np.concatenate([q[:1], q[0] + q[1:]])

    def angle_jacobian(self) -> FloatArray:
        r""":math:`A = \partial\varphi/\partial q`, shape (n_links, nv), constant:
        the angular velocities [rad/s] of the links are :math:`A\dot q`."""
        A = np.eye(self.nv)
        A[:, 0] = 1.0
        return A

    def shoulder(self, q: ArrayLike) -> FloatArray:
        r"""Position [m] of the child joints, :math:`p_0 + R(q_0)a`, shape (2,)."""
        g = self._geometry
        return g.base + rotation(self._q(q)[0]) @ g.hinge

    def support_hand(self, q: ArrayLike) -> FloatArray:
        """Position [m] of joint 1, the grip: the base point, whatever ``q``, (2,)."""
        self._q(q)
        return self._geometry.base.copy()

    def com_positions(self, q: ArrayLike) -> FloatArray:
        r"""Centres of mass [m] of the links, :math:`p_{ci}`, shape (n_links, 2)."""
        g = self._geometry
        phi = self.link_angles(q)
        shoulder = self.shoulder(q)
        points = [g.base + rotation(phi[0]) @ g.coms[0]]
        points += [shoulder + rotation(phi[j]) @ g.coms[j] for j in range(1, g.n_links)]
        return np.array(points)

    def com_jacobians(self, q: ArrayLike) -> FloatArray:
        r"""Jacobians :math:`\partial p_{ci}/\partial q` [m/rad], shape (n_links, 2, nv).

        Hub: column 0 is :math:`R(\varphi_0)Sc_0`. Child :math:`j`: column 0 is
        :math:`R(\varphi_0)Sa + R(\varphi_j)Sc_j`, column :math:`j` is
        :math:`R(\varphi_j)Sc_j`, the others are zero.
        """
        return np.array(
            [self._point_jacobian(q, i, c) for i, c in enumerate(self._geometry.coms)]
        )

    def _point_jacobian(self, q: ArrayLike, link: int, point: FloatArray) -> FloatArray:
        """Jacobian (2, nv) of a point fixed in the frame of ``link``."""
        g = self._geometry
        phi = self.link_angles(q)
        J = np.zeros((2, self.nv))
        J[:, 0] = rotation(phi[link]) @ _S @ point
        if link > 0:
            J[:, link] = J[:, 0]
            J[:, 0] = J[:, 0] + rotation(phi[0]) @ _S @ g.hinge
        return J

    def center_of_mass(self, q: ArrayLike) -> FloatArray:
        """Centre of mass [m] of the whole robot, shape (2,)."""
        masses = self._geometry.masses
        return masses @ self.com_positions(q) / masses.sum()

    def end_effector(self, q: ArrayLike) -> FloatArray:
        r"""End effector (the free hand) [m]: :math:`p_0 + R(\varphi_0)a +
        R(\varphi_e)t`, with :math:`t` the tip point in the frame of its link, (2,)."""
        g = self._geometry
        return self.shoulder(q) + rotation(self.link_angles(q)[g.tip_link]) @ g.tip

    def end_effector_jacobian(self, q: ArrayLike) -> FloatArray:
        r"""Jacobian [m/rad] of :meth:`end_effector`, shape (2, nv): column 0 is
        :math:`R(\varphi_0)Sa + R(\varphi_e)St`, the column of the tip's joint
        :math:`R(\varphi_e)St`, the others are zero."""
        g = self._geometry
        return self._point_jacobian(q, g.tip_link, g.tip)

    def end_effector_velocity(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        r"""Velocity [m/s] of the end effector, :math:`J(q)\dot q`, shape (2,)."""
        return self.end_effector_jacobian(q) @ self._v(v)

