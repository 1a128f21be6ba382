"""``HyperloopEMS-v0``: coil-voltage control of the levitation electromagnets of a hyperloop pod."""

from __future__ import annotations

from .ems_core import EMSConfig, EMSCore
from .hyperloop_v0 import HyperloopEnv, HyperloopVectorEnv

__all__ = ["HyperloopEMSEnv", "HyperloopEMSVectorEnv"]


class HyperloopEMSEnv(HyperloopEnv):
    r"""``Hyperloop-v0`` with the real electromagnet behind each bogie's force.

    The tube, pod, guideway, time step, costs and episode end are those of ``Hyperloop-v0``
    (:class:`~hyperloop_env.envs.hyperloop_v0.HyperloopEnv`). What changes is the actuator:
    the thesis's ideal force (its section 2.3.3) is replaced by one U-electromagnet per bogie
    (:mod:`hyperloop_env.electromagnet`, ``docs/EMS.md``), integrated inside the compiled step
    (:mod:`hyperloop_env.envs.ems_step`):

    .. math::

        F = k\left(\frac{i}{g}\right)^2,\quad k = \frac{\mu_0 N^2 A}{4},\qquad
        \dot\lambda = u - R\,i,\quad \lambda = L(g)\,i,\quad L(g) = \frac{\mu_0 N^2 A}{2g}
        + L_\sigma,

    with :math:`g = g_0 + e` the airgap, :math:`|u| \le V_{max}` and a two-quadrant chopper
    (:math:`0 \le i \le i_{max}`: the current cannot reverse, the magnet cannot push). The
    flux linkage is advanced with the trapezoidal rule in ``coil_substeps`` substeps per 1 ms
    physics step (second order in dt, measured; ``docs/EMS.md`` section 3). Linearised at the
    nominal point the magnet is a negative stiffness :math:`k_s = 2F_0/g_0` = 2.06e6 N/m and a
    current gain :math:`k_i = 2F_0/i_0` = 830 N/A (baseline magnet, 10.3 kN per bogie).

    **Action space** ``Box(-1, 1, (n,), float32)``, one value per bogie (lead first), clipped
    to [-1, 1] and held over the next ``frame_skip`` physics steps; ``a = 0`` holds the
    nominal point in every mode:

    ==============  ========================================================  ======
    ``action_mode`` command of bogie i                                        unit
    ==============  ========================================================  ======
    ``"voltage"``   coil voltage :math:`u_i = R i_{0,i} + a_i V_{max}`,          V
                    clipped to :math:`\pm V_{max}` (the default)
    ``"current"``   current reference :math:`i_{ref} = i_{0,i} + a_i (i_{max} -   A
                    i_{0,i})`, clipped to :math:`[0, i_{max}]`, for the inner PI
                    current loop that runs in the compiled step
    ``"residual"``  force demand :math:`F^{PID}_i + a_i s F^{st}_i` (base PID      N
                    of ``base_gains``, as ``Hyperloop-v0``'s residual mode) ->
                    closed-form inverse force law :math:`i = g^*\sqrt{F/k}` at
                    the predicted gap -> the inner PI current loop
    ==============  ========================================================  ======

    The inner loop is the PI of :func:`~hyperloop_env.electromagnet_step.current_loop_step`
    (anti-windup by conditional integration), its zero on the coil pole so that
    :math:`i/i_{ref} = \omega_c/(s + \omega_c)` at the nominal gap, bandwidth
    ``current_bandwidth_hz`` (:math:`k_p = \omega_c L_0`, :math:`k_i = \omega_c R`).

    **Observation space** ``Box(-10, 10, (4n + 2,), float32)`` (``(5n + 2,)`` with
    ``preview=True``, ``(4n + 2 + n(P + 1),)`` with ``preview="measured"``, as in
    ``Hyperloop-v0``):

    ========================  ===================================  ============  =======
    index                     quantity                             unit          scale
    ========================  ===================================  ============  =======
    ``0 .. n-1``              airgap deviation e_i (+ = wider)     m             1e-3
    ``n .. 2n-1``             its rate (difference over a step)    m/s           0.1
    ``2n .. 3n-1``            bogie vertical acceleration (+ down) m/s^2         50
    ``3n``                    body heave acceleration (+ down)     m/s^2         1
    ``3n+1``                  body pitch rate (+ nose down)        rad/s         0.01
    ``3n+2 .. 4n+1``          preview (``preview=True`` only)      m             1e-3
    ``3n+2 + i(P+1) + j``     measured preview (``"measured"``)    m             1e-3
    last n                    coil current i_i - i_{0,i}           A             10
    ========================  ===================================  ============  =======

    All channels but the last n are ``Hyperloop-v0``'s, in its order (``sensor_noise``
    applies to all); only ``obs_mode="sensors"`` exists.

    **Reward**: ``Hyperloop-v0``'s three terms, ``r = r_gap + r_acc + r_effort``, with the
    force the magnet actually made. ``info`` adds, over the last env step:
    ``coil_current_a``, ``coil_voltage_v`` (mean applied) per bogie,
    ``coil_power_w_per_t`` (levitation loss :math:`\sum_i R i_i^2`, W per tonne of pod),
    ``electrical_power_w_per_t`` (:math:`\sum_i u_i i_i`, the same plus the change of
    magnetic energy and the magnets' mechanical work) and ``voltage_limit_share`` (share of
    coil substeps whose command hit :math:`\pm V_{max}`).

    **Starting state**: ``Hyperloop-v0``'s static equilibrium over the drawn guideway, each
    coil carrying the current that makes its bogie's static force at its gap
    (:math:`i_{0,i} = g_0\sqrt{F^{st}_i/k}` = 24.8 A at the baseline), the PI integrators
    preloaded with the holding voltage :math:`R i_0`, so that ``a = 0`` in ``"voltage"`` or
    ``"current"`` mode holds the pod on a smooth guideway (to within the open-loop
    instability: the magnet is unstable without feedback).

    **Episode end**: as ``Hyperloop-v0`` (magnet contact at gap 0, loss of lift at
    ``max_gap``, non-finite state; truncation when the pod has left the tube or after
    ``max_episode_steps``).

    **Arguments**: all of ``Hyperloop-v0``'s (episode length from ``max_episode_steps``,
    bogie ``layout``, ``magnet_filter``, start state, surface ``profile`` through
    ``reset(options={"profile": ...})``, action and ``render_mode`` checks, all the same)
    except ``force_max`` (the current limit bounds the force), ``obs_mode="full"`` and
    ``randomize``: domain randomisation is refused (``ValueError`` naming ``randomize``),
    because each coil's nominal current :math:`i_{0,i}`, holding voltage :math:`R i_{0,i}`
    and the power-per-tonne scale are computed once per env from the nominal pod, not
    redrawn per pod at each reset; plus

    * ``electromagnet``: an :class:`~hyperloop_env.electromagnet.ElectromagnetParams`
      (default the cited baseline: N = 640, A = 0.013 m^2, R = 1.86 ohm, V_max = 330 V,
      i_max = 60 A), and flat overrides ``turns``, ``pole_area``, ``resistance``,
      ``voltage_max``, ``current_max``, ``leakage_inductance`` (``magnet_length`` is the
      guideway filter length, as in ``Hyperloop-v0``, not the coil's); its
      nominal gap is the env's ``nominal_gap`` and its nominal force the largest static
      share (a nominal point beyond ``current_max`` or ``voltage_max`` raises
      ``ValueError`` naming that parameter);
    * ``base_gains`` (residual mode): default ``None``, Table 4.1 with the per-bogie
      derivative gain capped by the coil's force slew rate,
      :math:`k_d \le k_i (V_{max} - R i_0) / L_0 / a_d`, :math:`a_d` = 60 m/s^2
      (:func:`~hyperloop_env.electromagnet.slew_limited_gains`: 11,739 instead of 24,248
      N s/m per bogie at 330 V, no cap from about 620 V; the ``cascade`` controller's outer
      loop); a ``PIDGains`` given is used as it is;
    * ``action_mode`` = ``"voltage"`` | ``"current"`` | ``"residual"``;
      ``current_bandwidth_hz`` = 100 (inner loop); ``coil_substeps`` = 4 (electrical
      substeps per physics step, h = 0.25 ms; the discrete inner loop is the designed
      first-order one advanced by h/2, so its 63 % time is 1/omega_c - h/2: 8 % short at
      100 Hz with 4 substeps, 3 % with 10; keep ``2 pi f_c dt / coil_substeps <= 0.16``).

    **Version history**

    * v0: initial version.
    * v0 (2026-12-15, energy-consistent coil): the coil's resistive term at the step's mean
      gap and the gap predicted from the bogie's Newmark state and the surface at
      :math:`t + \Delta t` (the energy balance closes to the force change times the
      prediction error, 3e-4 of the input with the cascade instead of 7e-3); the
      residual mode's default base PID slew-limited (``base_gains`` above; the uncapped
      Table 4.1 PID lost seeds 2075 and 2124 with zero residual). Results of the
      ``"voltage"`` and ``"current"`` modes move by the changed discretisation only.
    """

    config_class = EMSConfig
    core_class = EMSCore


class HyperloopEMSVectorEnv(HyperloopVectorEnv):
    """Native batched ``HyperloopEMS-v0`` (same arguments and specification as
    :class:`HyperloopEMSEnv`; autoreset and seeding as
    :class:`~hyperloop_env.envs.hyperloop_v0.HyperloopVectorEnv`)."""

    config_class = EMSConfig
    core_class = EMSCore
