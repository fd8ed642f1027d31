"""The augmented state ``x^a = (x, w)`` and its prediction over one event's input pieces.

The truth holds each grid step's input noise ``w`` over the whole step (see
:mod:`agv.filters.timeline`), so the filters carry it in the state: ``x^a = (x, w)``,
of size ``n_a = n + m``. Every filter run starts from the augmented prior

    x^a_0 = (x_0, 0),   P^a_0 = blockdiag(P_0, Q),

and predicts from one event to the next over the pieces ``(h_i, u_i)`` into which the
nominal input's edges cut the interval (one piece when no edge falls inside it):

    x <- f_d(x, u_i + w; h_i)  for each piece in turn,

with, to first order, the Jacobians composed over the pieces,

    F = F_p ... F_1,   D = sum_i F_p ... F_(i+1) D_i,

and the augmented transition

    A = [[F, D], [0, I]]  inside a grid step (the noise stays),
    A = [[F, D], [0, 0]]  at a grid time (the step's noise leaves; a fresh one enters).

The EKF (:mod:`agv.filters.extended`), the EKF linearised at the truth (:mod:`agv.bound`)
and the Van Trees bound (:mod:`agv.van_trees`) share these; the UKF pushes its sigma points
through :func:`flow`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from agv.filters.system import System

#: The pieces of one event's prediction: durations, s, and nominal inputs, shape (m,).
Pieces = Sequence[tuple[float, NDArray[np.float64]]]


def augmented_prior(
    x0: NDArray[np.float64], P0: NDArray[np.float64], Q: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The augmented prior ``(x0, 0)`` and ``blockdiag(P0, Q)`` of every run.

    Parameters
    ----------
    x0 : numpy.ndarray, shape (R, n)
        Initial means.
    P0 : numpy.ndarray, shape (n, n)
        Initial covariance.
    Q : numpy.ndarray, shape (m, m)
        Input-noise covariance.

    Returns
    -------
    mean : numpy.ndarray, shape (R, n + m)
    cov : numpy.ndarray, shape (R, n + m, n + m)
    """
    runs, n = x0.shape
    size = n + Q.shape[0]
    mean = np.zeros((runs, size))
    mean[:, :n] = x0
    cov = np.zeros((runs, size, size))
    cov[:, :n, :n] = P0
    cov[:, n:, n:] = Q
    return mean, cov


def flow(system: System, x: NDArray, w: NDArray, pieces: Pieces) -> NDArray:
    """The states after every piece in turn, ``x <- f_d(x, u_i + w; h_i)``, shape (N, n)."""
    for duration, nominal in pieces:
        x = system.flow(x, nominal + w, duration)
    return x


def linearised_flow(
    system: System, x: NDArray, w: NDArray, pieces: Pieces
) -> tuple[NDArray, NDArray, NDArray]:
    """:func:`flow` with its Jacobians ``F = dx/dx_0`` and ``D = dx/dw`` composed over the
    pieces (see the module's docstring).

    Parameters
    ----------
    system : System
    x : numpy.ndarray, shape (N, n)
    w : numpy.ndarray, shape (N, m)
        The input noise, held over every piece.
    pieces : sequence of (float, numpy.ndarray)
        At least one.

    Returns
    -------
    x : numpy.ndarray, shape (N, n)
    F : numpy.ndarray, shape (N, n, n)
    D : numpy.ndarray, shape (N, n, m)
    """
    (duration, nominal), *rest = pieces
    x, F, D = system.flow_jacobians(x, nominal + w, duration)
    for duration, nominal in rest:
        x, F_piece, D_piece = system.flow_jacobians(x, nominal + w, duration)
        F, D = F_piece @ F, F_piece @ D + D_piece
    return x, F, D


def augmented_transition(F: NDArray, D: NDArray, fresh_noise: bool) -> NDArray:
    """``A = [[F, D], [0, I]]``, or ``[[F, D], [0, 0]]`` at a grid time, shape (N, n_a, n_a)."""
    runs, n, m = D.shape
    A = np.zeros((runs, n + m, n + m))
    A[:, :n, :n] = F
    A[:, :n, n:] = D
    if not fresh_noise:
        A[:, n:, n:] = np.eye(m)
    return A
