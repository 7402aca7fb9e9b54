r"""Environment hypersurfaces :math:`\Phi(x) = 0` of (8.2) and their tangent coordinates (8.5).

A rigid environment is a hypersurface :math:`\Phi(x) = 0` in the end-effector position space
:math:`x \in \mathbb{R}^{n_0}` (here one surface, :math:`m = 1`). The constrained-motion design
needs, besides :math:`\Phi`, coordinates :math:`r_p = \psi(x) \in \mathbb{R}^{n_0 - 1}` along the
surface, independent of :math:`\Phi`, so that :math:`r = [r_f; r_p] = [\Phi(x); \psi(x)]` (8.5) is a
local diffeomorphism with :math:`J_x = \partial r/\partial x = [D; J_{xp}]` (8.6)–(8.7).

Every surface here is a *signed distance* (:math:`\lVert\nabla\Phi\rVert = 1` on the surface), so
the multiplier :math:`\lambda` of :math:`F_n = D^T\lambda` (8.3) is the normal force in [N]
(negative when the robot pushes on the environment, the sign convention of (8.57)).

Each class gives :math:`\Phi`, :math:`D = \nabla\Phi`, :math:`\nabla^2\Phi`, :math:`\psi`,
:math:`\partial\psi/\partial x`, :math:`\partial^2\psi/\partial x^2` and the inverse map
:meth:`point` (the surface point with coordinates :math:`r_p`), which serves initialization.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from arc_pin.errors import NonFiniteError, ParameterError, ShapeError

__all__ = ["Surface", "Circle", "Plane"]


def _point(x, n: int, what: str = "x") -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != (n,):
        raise ShapeError(f"{what} must have shape ({n},) (end-effector position [m]); got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{what} must be finite; got {a}")
    return a


class Surface:
    r"""A rigid hypersurface :math:`\Phi(x) = 0` in :math:`\mathbb{R}^{n_0}` with tangent coordinates.

    Subclasses implement :meth:`phi_terms` and :meth:`psi_terms`; :meth:`point` is optional.

    Attributes:
        dim: :math:`n_0`, the dimension of the position space [m].
    """

    dim: int = 2

    def phi_terms(self, x) -> tuple[float, np.ndarray, np.ndarray]:
        r""":math:`(\Phi(x)\ [m],\ \nabla\Phi\ (n_0,),\ \nabla^2\Phi\ (n_0, n_0)\ [1/m])`."""
        raise NotImplementedError

    def psi_terms(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""Tangent coordinates and derivatives.

        Returns :math:`\psi(x)` (n0-1,) [m], :math:`\partial\psi/\partial x` (n0-1, n0) and
        :math:`\partial^2\psi/\partial x^2` (n0-1, n0, n0) [1/m].
        """
        raise NotImplementedError

    def point(self, r_p) -> np.ndarray:
        r"""The surface point :math:`x` with :math:`\Phi(x) = 0`, :math:`\psi(x) = r_p` [m]."""
        raise NotImplementedError

    # convenience
    def phi(self, x) -> float:
        r""":math:`\Phi(x)` [m] (8.2)."""
        return self.phi_terms(x)[0]

    def gradient(self, x) -> np.ndarray:
        r""":math:`D(x) = \partial\Phi/\partial x` (8.3), shape (n0,)."""
        return self.phi_terms(x)[1]

    def hessian(self, x) -> np.ndarray:
        r""":math:`\partial^2\Phi/\partial x^2`, shape (n0, n0) [1/m]."""
        return self.phi_terms(x)[2]

    def coordinates(self, x) -> np.ndarray:
        r""":math:`r = [\Phi(x); \psi(x)]` (8.5), shape (n0,) [m]."""
        return np.concatenate(([self.phi_terms(x)[0]], self.psi_terms(x)[0]))


class Circle(Surface):
    r"""The circle (8.55) :math:`\Phi(x) = \lVert x - c\rVert - R` with arc length (8.56) as :math:`r_p`.

    .. math::
        r_f = \sqrt{\Delta x^2 + \Delta y^2} - R, \qquad r_p = R\,\vartheta_s, \quad
        \vartheta_s = \operatorname{atan2}(\Delta x, \Delta y),

    with :math:`(\Delta x, \Delta y) = x - c`: the angle is measured from the :math:`+y` axis toward
    :math:`+x`, as in Fig. 8.1 (:math:`\vartheta_s = \tan^{-1}(x/y)` of (8.56) on the upper half).
    :math:`r_p` is orthogonal to :math:`r_f` (:math:`\nabla\psi\perp\nabla\Phi`).

    Args:
        center: :math:`c` (2,) [m], in the frame of the end-effector positions.
        radius: :math:`R > 0` [m].
    """

    dim = 2

    def __init__(self, center, radius: float):
        self.center = _point(center, 2, "center")
        self.center.setflags(write=False)
        if not (np.isfinite(radius) and radius > 0):
            raise ParameterError(f"Circle radius must be finite and > 0 [m]; got {radius}")
        self.radius = float(radius)

    def _d(self, x):
        d = _point(x, 2) - self.center
        rho2 = float(d @ d)
        if rho2 < 1e-24:
            raise ParameterError(
                f"the circle's coordinates are singular at its center {self.center.tolist()}"
            )
        return d, rho2

    def phi_terms(self, x):
        r"""See :meth:`Surface.phi_terms`; :math:`\nabla^2\Phi = (I - nn^T)/\rho`."""
        d, rho2 = self._d(x)
        rho = np.sqrt(rho2)
        n = d / rho
        return rho - self.radius, n, (np.eye(2) - np.outer(n, n)) / rho

    def psi_terms(self, x):
        """See :meth:`Surface.psi_terms`."""
        (a, b), rho2 = self._d(x)
        R = self.radius
        psi = np.array([R * np.arctan2(a, b)])
        jac = R / rho2 * np.array([[b, -a]])
        hess = R / rho2**2 * np.array([[[-2 * a * b, a * a - b * b], [a * a - b * b, 2 * a * b]]])
        return psi, jac, hess

    def point(self, r_p) -> np.ndarray:
        r""":math:`c + R[\sin(r_p/R), \cos(r_p/R)]` [m]."""
        th = float(np.asarray(r_p, dtype=float).reshape(-1)[0]) / self.radius
        return self.center + self.radius * np.array([np.sin(th), np.cos(th)])

    def __repr__(self) -> str:
        return f"Circle(center={self.center.tolist()}, radius={self.radius})"


class Plane(Surface):
    r"""A hyperplane :math:`\Phi(x) = \hat n^T(x - x_0)` with Cartesian tangent coordinates.

    .. math::
        r_f = \hat n^T (x - x_0), \qquad r_p = T^T (x - x_0),

    where :math:`T` (n0, n0-1) is an orthonormal basis of the plane (for :math:`n_0 = 2`,
    :math:`T = [\hat n_y; -\hat n_x]`, i.e. :math:`\hat n` rotated by −90°). Both Hessians vanish.

    Args:
        point: a point :math:`x_0` of the plane (n0,) [m].
        normal: a normal vector (n0,), normalized here; the side it points to is :math:`\Phi > 0`.
    """

    def __init__(self, point, normal):
        n = np.asarray(normal, dtype=float)
        if n.ndim != 1 or n.size < 2:
            raise ShapeError(f"normal must be a vector (n0,) with n0 >= 2; got shape {n.shape}")
        self.dim = n.size
        self.origin = _point(point, self.dim, "point")
        nn = np.linalg.norm(n)
        if not np.isfinite(nn) or nn < 1e-12:
            raise ParameterError(f"normal must be finite and non-zero; got {n}")
        self.normal = n / nn
        if self.dim == 2:
            self.basis = np.array([[self.normal[1]], [-self.normal[0]]])
        else:
            self.basis = scipy.linalg.null_space(self.normal[None, :])
        for a in (self.origin, self.normal, self.basis):
            a.setflags(write=False)

    def phi_terms(self, x):
        """See :meth:`Surface.phi_terms` (zero Hessian)."""
        x = _point(x, self.dim)
        return float(self.normal @ (x - self.origin)), self.normal.copy(), np.zeros((self.dim, self.dim))

    def psi_terms(self, x):
        """See :meth:`Surface.psi_terms` (zero Hessian)."""
        x = _point(x, self.dim)
        k = self.dim - 1
        return self.basis.T @ (x - self.origin), self.basis.T.copy(), np.zeros((k, self.dim, self.dim))

    def point(self, r_p) -> np.ndarray:
        r""":math:`x_0 + T r_p` [m]."""
        return self.origin + self.basis @ np.asarray(r_p, dtype=float).reshape(self.dim - 1)

    def __repr__(self) -> str:
        return f"Plane(point={self.origin.tolist()}, normal={self.normal.tolist()})"
