"""Typed containers of the compiled time step: operators (built once) and states (stepped).

An *operator* holds everything that stays constant while a configuration runs: factorised
effective matrices, band storage, Newmark constants, geometry, motion. It is built once per
configuration (:meth:`Tube.newmark_operator <hyperloop_env.tube.Tube.newmark_operator>`,
:meth:`PodModel.newmark_operator <hyperloop_env.pod.PodModel.newmark_operator>`,
:class:`~hyperloop_env.simulator.Simulator`, :class:`~hyperloop_env.batch.BatchSimulator`).
A *state* holds the arrays a step updates in place. The kernels of
:mod:`hyperloop_env.timestep` take these containers, as in gymnax's
``step(state, action, params)``: Numba compiles a ``NamedTuple`` to a struct, so grouping
costs nothing in the hot loop.

Shapes: ``n_free`` reduced tube DOFs, ``n`` bogies, ``n + 2`` pod DOFs (bogies, body heave,
pitch; :mod:`hyperloop_env.conventions`), ``B`` pods of a batch, ``S`` guideway samples.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "BatchOperator",
    "BatchState",
    "PIDState",
    "PodOperator",
    "RunRecord",
    "Scratch",
    "StepOperator",
    "TubeGeometry",
    "TubeOperator",
]


class TubeOperator(NamedTuple):
    """One Newmark step of the tube with Rayleigh damping ``C = mu M + lambda K``.

    Attributes
    ----------
    factor : ndarray, shape (n_free, 4)
        Banded ``L D L^T`` factor of ``K_eff`` (layout of :func:`~.banded.band_ldl_solve`).
    mass_band : ndarray, shape (7, n_free)
        M in diagonal band storage.
    stiffness_damping_band : ndarray, shape (7, n_free)
        ``lambda K`` in diagonal band storage [N s/m].
    a : ndarray, shape (8,)
        Newmark constants of Table 2.1 (:class:`~hyperloop_env.newmark.NewmarkConstants`).
    mass_damping : float
        ``mu`` [1/s].
    """

    factor: np.ndarray
    mass_band: np.ndarray
    stiffness_damping_band: np.ndarray
    a: np.ndarray
    mass_damping: float


class TubeGeometry(NamedTuple):
    """Where a point of the tube sits in the mesh (for :func:`~.timestep.shape_at`).

    Attributes
    ----------
    length : float
        Tube (or window) length [m].
    element_length : float
        [m], all elements equal.
    n_elements : int
    shear_parameter : float
        Timoshenko ``phi = 12 EI / (kappa G A le^2)`` [-].
    element_dofs : ndarray of int64, shape (n_elements, 4)
        Reduced DOF of each element's (w, theta) at both ends, -1 where removed.
    """

    length: float
    element_length: float
    n_elements: int
    shear_parameter: float
    element_dofs: np.ndarray


class PodOperator(NamedTuple):
    """One Newmark step of the pod (eq. 2.10 with the pod's dense matrices).

    Attributes
    ----------
    factor : ndarray, shape (n + 2, n + 2)
        Lower Cholesky factor of ``K_eff = K + a0 M + a1 C``.
    mass, damping : ndarray, shape (n + 2, n + 2)
        M [kg, kg m^2] and C.
    gravity : ndarray, shape (n + 2,)
        Gravity load [N, N, N m].
    offsets : ndarray, shape (n,)
        Bogie positions relative to the body centre [m] (lead first, <= 0 behind).
    a : ndarray, shape (8,)
        Newmark constants.
    """

    factor: np.ndarray
    mass: np.ndarray
    damping: np.ndarray
    gravity: np.ndarray
    offsets: np.ndarray
    a: np.ndarray


class StepOperator(NamedTuple):
    """The staggered coupled step of one pod (figure 2.5) and its motion.

    Attributes
    ----------
    tube : TubeOperator
    geometry : TubeGeometry
    pod : PodOperator
    force_max : float
        Magnet force limit [N]; forces are clipped to ``[0, force_max]``.
    x_start : float
        Body-centre position at step 0 [m].
    speed : float
        [m/s].
    dt : float
        Time step [s].
    """

    tube: TubeOperator
    geometry: TubeGeometry
    pod: PodOperator
    force_max: float
    x_start: float
    speed: float
    dt: float


class BatchOperator(NamedTuple):
    """:class:`StepOperator` plus the moving tube window and the guideway grid of a batch.

    Attributes
    ----------
    step : StepOperator
        With ``step.geometry`` the window's (``window_spans`` spans).
    span_length : float
        [m].
    n_spans_total : int
        Spans of the whole tube.
    window_spans : int
        Spans carried per pod (``n_spans_total`` for the full tube).
    window_behind : int
        Whole spans kept behind the last bogie before the window moves.
    shift_dofs : int
        Reduced DOFs per span (dropped when the window moves).
    profile_x0, profile_dx : float
        Grid of the guideway profiles [m].
    """

    step: StepOperator
    span_length: float
    n_spans_total: int
    window_spans: int
    window_behind: int
    shift_dofs: int
    profile_x0: float
    profile_dx: float


class BatchState(NamedTuple):
    """State of B pods, stepped in place.

    Attributes
    ----------
    u, v, a : ndarray, shape (B, n_free)
        Tube displacement, velocity, acceleration (window or full tube).
    z, zd, zdd : ndarray, shape (B, n + 2)
        Pod displacement ``[z_0..z_{n-1}, z_B, theta_B]`` and its rates.
    steps : ndarray of int64, shape (B,)
        Steps since each pod's reset.
    window_start : ndarray of int64, shape (B,)
        First span of each pod's window.
    forces : ndarray, shape (B, n)
        Magnet forces applied in the last step [N].
    tube_under_bogie, gap_error : ndarray, shape (B, n)
        Tube deflection under each bogie and the gap errors ``e = z - w - r`` [m].
    profiles : ndarray, shape (B, S)
        Guideway irregularity of each pod on the common grid [m].
    """

    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    z: np.ndarray
    zd: np.ndarray
    zdd: np.ndarray
    steps: np.ndarray
    window_start: np.ndarray
    forces: np.ndarray
    tube_under_bogie: np.ndarray
    gap_error: np.ndarray
    profiles: np.ndarray


class Scratch(NamedTuple):
    """Work arrays of one coupled step (no allocation in the time loop).

    Attributes
    ----------
    load_dofs : ndarray of int64, shape (n, 4)
        DOFs the magnet forces act on.
    load_w : ndarray, shape (n, 4)
        Their shape-function weights.
    work : ndarray, shape (3, n_free)
    pod_work : ndarray, shape (n + 2,)
    dofs : ndarray of int64, shape (4,)
    weights : ndarray, shape (4,)
    surface : ndarray, shape (n,)
        Guideway irregularity under each bogie at the step's end time [m]
        (:func:`~hyperloop_env.timestep.surface_ahead`).
    """

    load_dofs: np.ndarray
    load_w: np.ndarray
    work: np.ndarray
    pod_work: np.ndarray
    dofs: np.ndarray
    weights: np.ndarray
    surface: np.ndarray

    @classmethod
    def zeros(cls, n_bogies: int, n_free: int) -> Scratch:
        """Work arrays for ``n_bogies`` bogies on a tube of ``n_free`` DOFs."""
        return cls(np.zeros((n_bogies, 4), dtype=np.int64), np.zeros((n_bogies, 4)),
                   np.zeros((3, n_free)), np.zeros(n_bogies + 2), np.zeros(4, dtype=np.int64),
                   np.zeros(4), np.zeros(n_bogies))


class PIDState(NamedTuple):
    """Gains and states of independent discrete PID loops (eq. 2.23), any batch shape.

    Attributes
    ----------
    kp, ki, kd : ndarray, shape (..., n)
        Gains per loop [N/m, N/(m s), N s/m].
    integ : ndarray, shape (..., n)
        Integral of the error [m s].
    e_prev : ndarray, shape (..., n)
        Error of the previous sample [m].
    """

    kp: np.ndarray
    ki: np.ndarray
    kd: np.ndarray
    integ: np.ndarray
    e_prev: np.ndarray


class RunRecord(NamedTuple):
    """Time histories written by :func:`~hyperloop_env.timestep.run_pid_loop`; row k after step k.

    Attributes
    ----------
    z, zdd : ndarray, shape (K, n + 2)
        Pod displacements and accelerations.
    forces, gap_error, w_bogie : ndarray, shape (K, n)
        Applied magnet forces [N], gap errors [m], tube deflection under each bogie [m].
    w_probe : ndarray, shape (K, p)
        Tube deflection at the probe points [m].
    """

    z: np.ndarray
    zdd: np.ndarray
    forces: np.ndarray
    gap_error: np.ndarray
    w_probe: np.ndarray
    w_bogie: np.ndarray

    @classmethod
    def zeros(cls, n_rows: int, n_bogies: int, n_probes: int) -> RunRecord:
        """Zeroed records of ``n_rows`` rows."""
        return cls(np.zeros((n_rows, n_bogies + 2)), np.zeros((n_rows, n_bogies + 2)),
                   np.zeros((n_rows, n_bogies)), np.zeros((n_rows, n_bogies)),
                   np.zeros((n_rows, n_probes)), np.zeros((n_rows, n_bogies)))
