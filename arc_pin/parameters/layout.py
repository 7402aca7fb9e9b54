r"""The column layout of a parameter space and :func:`map_columns`, the linear parametrization (7.2).

A :class:`RegressorLayout` says how :math:`(f_0, Y)` of :math:`\phi = \phi_0 + P\theta` is formed
from the Slotine–Li regressor :math:`Y_{SL}` (:func:`arc_pin.dynamics.slotine_li_regressor`) and the
friction/armature columns. It is the public contract between a parameter space and code that calls
Pinocchio itself (the compiled controller step): its arrays travel packed as one int64 and one
float array (:attr:`RegressorLayout.ints`, :attr:`RegressorLayout.floats`), because a compiled call
pays per array argument, and :func:`layout_views` cuts them into the named arrays, in compiled code
and in Python alike (the one definition of the packing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arc_pin._jit import jit, matvec, view2d

__all__ = ["RegressorLayout", "layout_views", "map_columns"]

#: entries of :attr:`RegressorLayout.ints` before the index arrays: the identity flag and the sizes
L_IDENTITY, L_NV, L_P, L_ROWS, L_PHI0, L_TAIL = range(6)
_HEAD = 6


@jit
def layout_views(ints, floats):
    """``(identity, rows, P_rows, phi0_rb, nominal, tail_kind, tail_joint, P_tail)`` of a packed layout.

    ``ints`` = ``[identity, nv, p, len(rows), len(phi0_rb), len(tail), rows, tail_kind, tail_joint]``
    (int64) and ``floats`` = ``[P_rows, phi0_rb, nominal, P_tail]`` (row-major); the returned arrays
    are views (``identity`` a bool). See :class:`RegressorLayout` for their meaning.
    """
    nv, p, nr, n0, nt = ints[L_NV], ints[L_P], ints[L_ROWS], ints[L_PHI0], ints[L_TAIL]
    i1 = _HEAD + nr
    i2 = i1 + nt
    f1 = nr * p
    f2 = f1 + n0
    f3 = f2 + 3 * nv
    return (
        ints[L_IDENTITY] != 0,
        ints[_HEAD:i1],
        view2d(floats[:f1], nr, p),
        floats[f1:f2],
        view2d(floats[f2:f3], 3, nv),
        ints[i1:i2],
        ints[i2 : i2 + nt],
        view2d(floats[f3 : f3 + nt * p], nt, p),
    )


@jit
def map_columns(Ysl, dqr, ddqr, ints, floats):
    r"""The linear parametrization (7.2) :math:`(f_0, Y)` from the Slotine–Li regressor :math:`Y_{SL}`.

    .. math::
        Y = Y_{SL}[:, r]\,P_r + (\text{friction/armature columns}),\qquad
        f_0 = Y_{SL}\,\phi_{0,rb} + J_{a0}\circ\ddot q_r + F_{v0}\circ\dot q_r
            + F_{c0}\circ\mathrm{sign}(\dot q_r)

    with the packed layout ``(ints, floats)`` of a :class:`RegressorLayout` (its
    :meth:`~RegressorLayout.args`, cut by :func:`layout_views`): ``identity`` (:math:`Y = Y_{SL}`),
    ``rows`` :math:`r` and ``P_rows`` :math:`P_r` (the rigid-body rows of :math:`P` that are
    non-zero), ``phi0_rb`` (empty when zero), ``nominal`` (3, nv) = the nominal armature, viscous
    and Coulomb coefficients, and one entry per uncertain friction/armature row of :math:`P`
    (``tail_kind`` 0 armature, 1 viscous, 2 Coulomb; ``tail_joint``; ``P_tail``). Returns ``f0``
    (nv,) and ``Y`` (nv, p); ``Y`` is ``Ysl`` itself when the layout is the identity without
    friction/armature rows.

    The friction columns are taken at the reference velocity :math:`\dot q_r = \dot q - \sigma`
    (7.6), like the Coriolis term of :math:`Y_{SL}`, not at the measured :math:`\dot q`. The model
    error this leaves, :math:`F(\dot q) - F(\dot q_r)` with :math:`F(v) = F_v v + F_c\,\mathrm{sign}(v)`,
    is dissipative: :math:`\sigma^T(F(\dot q) - F(\dot q_r)) \ge 0` for :math:`F_v, F_c \ge 0`, because
    :math:`F` is monotone, so it only adds to the :math:`-\sigma^T K_\sigma\sigma` of the Lyapunov
    derivative (7.25). Its time shape is that of :math:`\dot q_r`, a function of the desired
    trajectory and the filtered errors, so the law does not push with the old sign of a measured
    velocity at each reversal, nor close a fast loop through a sampled velocity (docs/robots.md,
    "ASMC on z1 and xArm7"). For desired compensation (:math:`\dot q_r = \dot q = \dot q_d`) the
    two are the same.
    """
    identity, rows, P_rows, phi0_rb, nominal, tail_kind, tail_joint, P_tail = layout_views(ints, floats)
    n = dqr.shape[0]
    p = P_rows.shape[1]
    if identity:
        Y = Ysl.copy() if tail_kind.shape[0] else Ysl
    elif rows.shape[0]:
        Y = Ysl[:, rows] @ P_rows
    else:
        Y = np.zeros((n, p))
    f0 = matvec(Ysl, phi0_rb, np.empty(n)) if phi0_rb.shape[0] else np.zeros(n)
    if nominal[0].any():  # the terms that are identically zero are skipped
        f0 += nominal[0] * ddqr
    if nominal[1].any():
        f0 += nominal[1] * dqr
    if nominal[2].any():
        f0 += nominal[2] * np.sign(dqr)
    for t in range(tail_kind.shape[0]):
        j = tail_joint[t]
        k = tail_kind[t]
        s = ddqr[j] if k == 0 else (dqr[j] if k == 1 else np.sign(dqr[j]))
        Y[j] += s * P_tail[t]
    return f0, Y


@dataclass(frozen=True)
class RegressorLayout:
    r"""How a :class:`ParameterSpace` maps the regressor columns: the arguments of :func:`map_columns`.

    The public contract between a parameter space and the code that forms :math:`(f_0, Y)` from
    Pinocchio's regressor itself (the compiled controller step). Arrays are read-only.

    Attributes:
        nb, nv, p: bodies, joints, parameters.
        identity: :math:`Y = Y_{SL}` (θ is every link parameter, ``"links"``).
        rows: the rigid-body rows of :math:`P` that are non-zero (int64, columns of :math:`Y_{SL}`).
        P_rows: those rows of :math:`P`, (len(rows), p).
        phi0_rb: :math:`\phi_0` of the links (10 nb,), or empty when it is zero.
        nominal: (3, nv) nominal armature, viscous and Coulomb coefficients (rows of :math:`\phi_0`).
        tail_kind, tail_joint, P_tail: the uncertain armature/friction rows of :math:`P`.
        needs_rigid_body: whether :math:`Y_{SL}` is needed at all.
        ints, floats: the arrays above packed for :func:`map_columns` (see :func:`layout_views`).
    """

    nb: int
    nv: int
    p: int
    identity: bool
    rows: np.ndarray
    P_rows: np.ndarray
    phi0_rb: np.ndarray
    nominal: np.ndarray
    tail_kind: np.ndarray
    tail_joint: np.ndarray
    P_tail: np.ndarray
    needs_rigid_body: bool
    ints: np.ndarray
    floats: np.ndarray

    @classmethod
    def of(cls, phi0: np.ndarray, P: np.ndarray, nb: int, nv: int) -> RegressorLayout:
        r"""The layout of :math:`\phi = \phi_0 + P\theta` for ``nb`` bodies and ``nv`` joints."""
        k = 10 * nb
        p = P.shape[1]
        nz = np.nonzero(np.any(P != 0.0, axis=1))[0]
        rows = nz[nz < k].astype(np.int64)
        tail = nz[nz >= k]
        Prb = P[:k]
        identity = bool(p == k and np.array_equal(Prb, np.eye(k)))
        phi0_rb = phi0[:k] if np.any(phi0[:k] != 0.0) else np.zeros(0)

        tail_kind = (tail - k) // nv
        ints = np.concatenate(
            ([int(identity), nv, p, rows.size, phi0_rb.size, tail.size], rows, tail_kind, (tail - k) % nv)
        ).astype(np.int64)
        floats = np.concatenate(
            [np.asarray(a, dtype=float).reshape(-1) for a in (P[rows], phi0_rb, phi0[k:], P[tail])]
        )
        ints.setflags(write=False)
        floats.setflags(write=False)
        _, rows_v, P_rows, phi0_v, nominal, kind_v, joint_v, P_tail = layout_views(ints, floats)
        return cls(
            nb=nb,
            nv=nv,
            p=p,
            identity=identity,
            rows=rows_v,
            P_rows=P_rows,
            phi0_rb=phi0_v,
            nominal=nominal,
            tail_kind=kind_v,
            tail_joint=joint_v,
            P_tail=P_tail,
            needs_rigid_body=bool(rows.size) or bool(phi0_rb.size),
            ints=ints,
            floats=floats,
        )

    def args(self) -> tuple[np.ndarray, np.ndarray]:
        """The arguments of :func:`map_columns` after ``(Ysl, dqr, ddqr)``: ``(ints, floats)``."""
        return self.ints, self.floats
