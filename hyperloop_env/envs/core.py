"""Batched environment logic shared by ``Hyperloop-v0`` and its native vector env.

:class:`EnvConfig` holds and validates every keyword of the env; :class:`HyperloopCore` does
what an env does, for B pods at once and nothing more: it scales actions to forces, calls the
physics (:class:`~hyperloop_env.batch.BatchSimulator`), builds observations, computes the
reward terms and decides the end of each episode. The single env is the core with B = 1, so
the two agree step for step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from ..batch import BatchSimulator
from ..guideway import (
    DEFAULT_MAGNET_LENGTH,
    PSD_NAMES,
    GuidewayProfile,
    GuidewaySpec,
    filter_profile,
)
from ..operators import PIDState
from ..params import (
    BASELINE_MAGNET,
    BASELINE_POD,
    BASELINE_RUN,
    BASELINE_TUBE,
    TABLE_4_1,
    MagnetParams,
    ParameterError,
    PIDGains,
    PodParams,
    RunParams,
    TubeParams,
    check_compatible,
)
from ..pid import DiscretePID
from ..pod import PodModel
from ..timestep import specialize
from ..validation import check, non_negative_float, one_of, positive_float, positive_int
from . import env_step, randomization
from .env_step import EnvOperator, EnvState, ObsOperator, PodBatch

#: Observation scales: each raw sensor value [SI] is divided by its scale.
GAP_SCALE = 1.0e-3  # m: 1 mm of airgap deviation -> 1.0
GAP_RATE_SCALE = 0.1  # m/s
BOGIE_ACC_SCALE = 50.0  # m/s^2
BODY_ACC_SCALE = 1.0  # m/s^2
PITCH_RATE_SCALE = 0.01  # rad/s
OBS_CLIP = 10.0  # scaled observations are clipped to [-10, 10] (a saturated sensor)

_SENSOR_SCALES = np.array([GAP_SCALE, GAP_RATE_SCALE, BOGIE_ACC_SCALE, BODY_ACC_SCALE,
                           PITCH_RATE_SCALE])
#: ``preview`` values: none, the lead-bogie change (v0), the surface as the pod measures it
PREVIEW_MODES = (False, True, "measured")
#: Longest forward gap sensor [m] (a sensor on a boom).
LOOKAHEAD_LIMIT = 100.0
_TERM_REASONS = {0: None, 1: "magnet_contact", 2: "loss_of_lift", 3: "non_finite_state"}

_TUBE_FIELDS = {f.name for f in fields(TubeParams)}
_POD_FIELDS = {f.name for f in fields(PodParams)} - {"length"}
_POD_ALIASES = {"pod_length": "length"}


#: Upper bounds that keep every reward term finite: force deviations are at most
#: ``ACTION_SCALE_LIMIT`` static shares, magnet forces at most ``FORCE_MAX_LIMIT`` [N]
#: (10^5 times the baseline static share of 1.03e4 N).
ACTION_SCALE_LIMIT = 100.0
FORCE_MAX_LIMIT = 1e9


@dataclass(frozen=True)
class EnvConfig:
    """All keyword arguments of ``Hyperloop-v0`` (see its docstring for the meaning).

    Physical parameters come as ``tube``/``pod`` dataclasses and/or flat overrides (any field
    of :class:`TubeParams` or :class:`PodParams`; the pod's ``length`` is ``pod_length``).
    """

    tube: TubeParams = BASELINE_TUBE
    pod: PodParams = BASELINE_POD
    speed: float = BASELINE_RUN.speed
    dt: float = BASELINE_RUN.dt
    nominal_gap: float = BASELINE_MAGNET.nominal_gap
    max_gap: float | None = None
    force_max: float | None = None
    guideway: str = "german-low"
    guideway_method: str = "fft"
    magnet_length: float = DEFAULT_MAGNET_LENGTH
    anti_alias: bool = True
    frame_skip: int = 1
    action_mode: str = "direct"
    action_scale: float = 2.0
    base_gains: PIDGains = TABLE_4_1
    obs_mode: str = "sensors"
    sensor_noise: float = 0.0
    preview: bool | str = False
    preview_steps: int | None = None
    lookahead: float = 0.0
    w_gap: float = 1.0
    w_acc: float = 1.0
    w_effort: float = 0.01
    gap_cost_scale: float = 1.0e-3
    acc_cost_scale: float = 0.315
    tube_window: int | None = 6
    window_behind: int = 2
    max_episode_steps: int | None = None
    randomize: Any = None
    physics: dict = field(default_factory=dict)

    #: Allowed ``action_mode`` values (an env with an actuator stage has its own).
    ACTION_MODES: ClassVar[tuple[str, ...]] = ("direct", "residual")
    #: Env id in error messages.
    ENV_ID: ClassVar[str] = "Hyperloop-v0"

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EnvConfig:
        """Split flat physics overrides from env options; unknown keys raise ``TypeError``."""
        own = {f.name for f in fields(cls)} - {"physics"}
        opts = {k: v for k, v in kwargs.items() if k in own}
        rest = {k: v for k, v in kwargs.items() if k not in own}
        unknown = sorted(k for k in rest if k not in _TUBE_FIELDS | _POD_FIELDS | set(_POD_ALIASES))
        if unknown:
            allowed = sorted(own | _TUBE_FIELDS | _POD_FIELDS | set(_POD_ALIASES))
            raise TypeError(f"{cls.ENV_ID} got unknown keyword(s) {unknown}; allowed: {allowed}")
        tube = opts.pop("tube", BASELINE_TUBE)
        pod = opts.pop("pod", BASELINE_POD)
        if not isinstance(tube, TubeParams):
            raise ParameterError(f"tube={tube!r} is invalid: allowed is a TubeParams")
        if not isinstance(pod, PodParams):
            raise ParameterError(f"pod={pod!r} is invalid: allowed is a PodParams")
        tube = replace(tube, **{k: v for k, v in rest.items() if k in _TUBE_FIELDS})
        pod_over = {k: v for k, v in rest.items() if k in _POD_FIELDS}
        pod_over.update({_POD_ALIASES[k]: v for k, v in rest.items() if k in _POD_ALIASES})
        pod = replace(pod, **pod_over)
        return cls(tube=tube, pod=pod, physics=rest, **opts)

    def __post_init__(self) -> None:
        RunParams(speed=self.speed, dt=self.dt)
        MagnetParams(nominal_gap=self.nominal_gap)
        check("speed", self.speed, self.speed > 0, "> 0 (an episode is one traverse)")
        if self.max_gap is not None:
            check("max_gap", self.max_gap, self.max_gap > self.nominal_gap,
                  f"> nominal_gap={self.nominal_gap}")
        if self.force_max is not None:  # finite bounds: no reward term can overflow
            check("force_max", self.force_max, 0 < self.force_max <= FORCE_MAX_LIMIT,
                  f"(0, {FORCE_MAX_LIMIT:g}] N")
        if self.guideway != "smooth":
            one_of("guideway", self.guideway, ("smooth", *PSD_NAMES))
        non_negative_float("magnet_length", self.magnet_length, "m (0: point magnet)")
        one_of("anti_alias", self.anti_alias, (True, False))
        one_of("guideway_method", self.guideway_method, ("fft", "sinusoids"))
        positive_int("frame_skip", self.frame_skip)
        one_of("action_mode", self.action_mode, self.ACTION_MODES)
        positive_float("action_scale", self.action_scale)
        check("action_scale", self.action_scale, self.action_scale <= ACTION_SCALE_LIMIT,
              f"(0, {ACTION_SCALE_LIMIT:g}] (times the static force)")
        one_of("obs_mode", self.obs_mode, ("sensors", "full"))
        for name in ("sensor_noise", "w_gap", "w_acc", "w_effort"):
            non_negative_float(name, getattr(self, name))
        for name in ("gap_cost_scale", "acc_cost_scale"):
            positive_float(name, getattr(self, name))
        one_of("preview", self.preview, PREVIEW_MODES)
        non_negative_float("lookahead", self.lookahead, "m (0: no forward gap sensor)")
        if self.lookahead > 0 and self.preview != "measured":
            check("lookahead", self.lookahead, False,
                  "0 unless preview='measured' (the forward sensor feeds that preview)")
        check("lookahead", self.lookahead, self.lookahead <= LOOKAHEAD_LIMIT,
              f"[0, {LOOKAHEAD_LIMIT:g}] m")
        if self.preview_steps is None:
            object.__setattr__(self, "preview_steps", self.natural_preview_steps
                               if self.preview == "measured" else 10)
        if self.preview == "measured":
            check("preview_steps", self.preview_steps,
                  isinstance(self.preview_steps, (int, np.integer)) and self.preview_steps >= 0,
                  "an integer >= 0 (steps of preview per bogie)")
        else:
            positive_int("preview_steps", self.preview_steps)
        object.__setattr__(self, "randomize", randomization.parse_randomize(self.randomize))
        v_hi = self.speed_range[1]
        if v_hi != self.speed:
            check_compatible(self.tube, self.pod, RunParams(speed=v_hi, dt=self.dt))
        if self.max_episode_steps is not None:
            check("max_episode_steps", self.max_episode_steps, self.max_episode_steps >= 1,
                  ">= 1 or None")

    @property
    def natural_preview_steps(self) -> int:
        """Steps of measured preview the last bogie has at the slowest speed:
        ``ceil((offset_0 - offset_{n-1} + lookahead) / (v_min dt))`` (67 for the baseline pod
        at 300 m/s, 77 with a 3 m forward sensor)."""
        reach = float(self.pod.offsets[0] - self.pod.offsets[-1]) + float(self.lookahead)
        return math.ceil(reach / (self.speed_range[0] * self.dt) - 1e-9)

    @property
    def run(self) -> RunParams:
        return RunParams(speed=self.speed, dt=self.dt)

    @property
    def static_forces(self) -> np.ndarray:
        return self.pod.static_magnet_forces

    @property
    def speed_range(self) -> tuple[float, float]:
        """(slowest, fastest) speed [m/s] of an episode (``speed`` twice unless randomised)."""
        return randomization.bounds(self.randomize, "speed", float(self.speed))

    def guideway_spec(self, psd: str | None = None, speed: float | None = None) -> GuidewaySpec:
        """Spec of the irregularity a bogie meets (``psd`` default: ``guideway``).

        ``anti_alias=True`` (default): :meth:`GuidewaySpec.for_run` at ``speed`` (default
        ``speed``), band-limited to ``1/(2 speed dt)``, on the grid that the slowest speed of
        :attr:`speed_range` needs for linear interpolation, magnets of ``magnet_length``.
        ``anti_alias=False``: the thesis's band up to 2 cycle/m on its 0.1 m grid (aliases
        above ``1/(2 speed dt)``), magnets of ``magnet_length``.
        """
        name = self.guideway if psd is None else psd
        name = None if name == "smooth" else name
        if self.anti_alias:
            kw = {"magnet_length": float(self.magnet_length), "method": self.guideway_method}
            grid = GuidewaySpec.for_run(name, self.speed_range[0], self.dt, **kw).dx
            spec = GuidewaySpec.for_run(name, self.speed if speed is None else speed, self.dt,
                                        **kw)
            return replace(spec, dx=grid)
        return GuidewaySpec(psd=name, method=self.guideway_method,
                            magnet_length=float(self.magnet_length))

    def surface_seen(self, profile: GuidewayProfile, x0: float, dx: float, n: int,
                     speed: float | None = None) -> np.ndarray:
        """A given surface (e.g. measured) as the bogies meet it, on the grid ``x0 + j dx``.

        Resampled onto the grid, then averaged over ``magnet_length`` and, with
        ``anti_alias``, band-limited to the spec's ``f_max`` at ``speed`` (default ``speed``)
        (:func:`~hyperloop_env.guideway.filter_profile`), as the generated profiles are.
        """
        profile.check_covers(x0, x0 + dx * (n - 1))
        vals = profile.resampled(x0, dx, n)
        spec = self.guideway_spec("german-low", speed)
        f_max = spec.f_max if self.anti_alias else math.inf
        if self.magnet_length == 0 and not math.isfinite(f_max):
            return vals
        return filter_profile(vals, dx, float(self.magnet_length), f_max)

    @property
    def magnet(self) -> MagnetParams:
        """Force limit: ``force_max`` or, by default, 3 x the largest static share [N]."""
        fmax = (
            self.force_max if self.force_max is not None else 3.0 * float(self.static_forces.max())
        )
        return MagnetParams(nominal_gap=self.nominal_gap, force_max=fmax)

    @property
    def actuator_obs_channels(self) -> int:
        """Sensor channels an actuator stage appends per pod (none for the ideal force)."""
        return 0

    @property
    def base_pid_gains(self) -> PIDGains:
        """Gains of the residual mode's base PID: ``base_gains``."""
        return self.base_gains

    @property
    def gap_limits(self) -> tuple[float, float]:
        """Allowed gap-error range [m]: contact at gap 0, loss of lift at ``max_gap``."""
        top = self.max_gap if self.max_gap is not None else 2.0 * self.nominal_gap
        return -self.nominal_gap, top - self.nominal_gap


def episode_steps_estimate(cfg: EnvConfig) -> float:
    """Physics steps for the last bogie to leave the tube at the slowest speed the env can
    draw: (tube + pod length) / (v_min dt)."""
    return (cfg.tube.length + cfg.pod.length) / (cfg.speed_range[0] * cfg.dt)


def check_episode_size(cfg: EnvConfig, n_envs: int) -> None:
    """Refuse an env whose per-episode arrays would exceed the memory limit.

    The core keeps the lead bogie's surface history (steps x pods, float64); the scorecard
    and recorders keep several more such arrays per bogie (see :mod:`hyperloop_env.limits`).
    """
    from ..limits import check_size

    steps = episode_steps_estimate(cfg)
    if cfg.max_episode_steps is not None:
        steps = min(steps, float(cfg.max_episode_steps) * cfg.frame_skip)
    check_size("speed", cfg.speed_range[0], 8.0 * steps, steps)
    check_size("num_envs", n_envs, 8.0 * steps * n_envs, steps * n_envs)


def obs_size(cfg: EnvConfig) -> int:
    """Length of one observation: ``3n + 2`` (+ n with ``preview=True``, + n (P + 1) with
    ``preview="measured"``, P = ``preview_steps``) or ``2(n + 2) + 5n`` (full), plus the
    actuator's channels (:attr:`EnvConfig.actuator_obs_channels`)."""
    n = cfg.pod.n_bogies
    if cfg.obs_mode == "full":
        return 2 * (n + 2) + 5 * n + cfg.actuator_obs_channels
    if cfg.preview == "measured":
        return 3 * n + 2 + n * (int(cfg.preview_steps) + 1) + cfg.actuator_obs_channels
    return 3 * n + 2 + (n if cfg.preview else 0) + cfg.actuator_obs_channels


def make_spaces(cfg: EnvConfig) -> tuple[spaces.Box, spaces.Box]:
    """(action space, observation space) of one pod: ``Box(-1, 1, (n,))``, ``Box(-10, 10, (d,))``.

    The one place the spaces are built; every env form (single, vector, SB3) uses it.
    """
    action = spaces.Box(-1.0, 1.0, (cfg.pod.n_bogies,), np.float32)
    observation = spaces.Box(-OBS_CLIP, OBS_CLIP, (obs_size(cfg),), np.float32)
    return action, observation


class HyperloopCore:
    """Env logic for B pods (see ``Hyperloop-v0`` for the specification).

    It owns a :class:`~hyperloop_env.batch.BatchSimulator` and steps it through the
    simulator's public operator and state (:attr:`BatchSimulator.operator`,
    :attr:`BatchSimulator.state`) with the env's own typed operator and state
    (:class:`~hyperloop_env.envs.env_step.EnvOperator`,
    :class:`~hyperloop_env.envs.env_step.EnvState`), all built here once.

    Parameters
    ----------
    cfg : EnvConfig
    n_envs : int
        Batch size B.
    """

    def __init__(self, cfg: EnvConfig, n_envs: int) -> None:
        self.cfg = cfg
        check_episode_size(cfg, n_envs)
        grid_dx = cfg.guideway_spec("german-low").dx
        x0 = -float(cfg.pod.offsets[0]) + float(cfg.pod.offsets[-1]) - 1.0
        # the profile grid does not depend on ``lookahead`` (same seed, same guideway for every
        # sensor set): a forward sensor past its end reads the end value, at points no bogie
        # reaches in the episode
        x1 = cfg.tube.length + cfg.pod.length + 1.0
        grid = (x0, grid_dx, math.ceil((x1 - x0) / grid_dx) + 1)
        self.sim = BatchSimulator(cfg.tube, cfg.pod, cfg.run, cfg.magnet, n_envs=n_envs,
                                  window_spans=cfg.tube_window, window_behind=cfg.window_behind,
                                  profile_grid=grid)
        self.B = n_envs
        self.n = cfg.pod.n_bogies
        self.f_static = cfg.static_forces
        self.df = cfg.action_scale * self.f_static
        #: physics steps of a passage at the nominal speed; per pod: :attr:`traverse`
        self.episode_steps = self.sim.traverse_steps
        # per-pod physics (nominal unless randomised): pod operator, speed, forces, passage
        nominal = self.sim.operator.step
        self.pods = PodBatch(*(np.repeat(m[None], n_envs, axis=0) for m in (
            nominal.pod.factor, nominal.pod.mass, nominal.pod.damping, nominal.pod.gravity)),
            speed=np.full(n_envs, float(cfg.speed)),
            force_max=np.full(n_envs, float(nominal.force_max)))
        self.f_static_b = np.repeat(self.f_static[None], n_envs, axis=0)
        self.df_b = cfg.action_scale * self.f_static_b
        self.traverse = np.full(n_envs, self.episode_steps, dtype=np.int64)
        self.draws: list[dict[str, float] | None] = [None] * n_envs
        self.max_env_steps = (None if cfg.max_episode_steps is None
                              else int(cfg.max_episode_steps))
        self.spec = None if cfg.guideway == "smooth" else cfg.guideway_spec()
        self.residual = cfg.action_mode == "residual"
        self.env_steps = np.zeros(n_envs, dtype=np.int64)
        self.e_prev = np.zeros((n_envs, self.n))
        self.w_prev = np.zeros((n_envs, self.n))
        self.last_costs = np.zeros((n_envs, 3))
        off = cfg.pod.offsets
        self.lag_offset0 = float(off[0])
        self.lag_steps = np.repeat(np.rint((off[0] - off) / (cfg.speed * cfg.dt)).astype(
            np.int64)[None], n_envs, axis=0)
        #: Base PID of residual mode (its integral preloaded at each reset).
        self.base_pid = DiscretePID(cfg.base_pid_gains, self.n, cfg.dt, batch=n_envs)
        lo, hi = cfg.gap_limits
        self.operator = EnvOperator(
            self.sim.operator, self.pods, self.f_static_b, self.df_b, self.residual,
            int(cfg.frame_skip),
            np.array([cfg.w_gap, cfg.w_acc, cfg.w_effort]), float(cfg.gap_cost_scale),
            float(cfg.acc_cost_scale), float(lo), float(hi), float(cfg.lookahead))
        self.sensor_lag = self._sensor_lag(np.full(n_envs, float(cfg.speed)), off)
        mode = {False: 0, True: 1, "measured": 2}[cfg.preview]
        self.obs_operator = ObsOperator(float(cfg.dt * cfg.frame_skip), mode,
                                        self.lag_steps, int(cfg.preview_steps), _SENSOR_SCALES,
                                        OBS_CLIP, self.sensor_lag, float(cfg.lookahead),
                                        int(cfg.frame_skip))
        pid = self.base_pid
        self.state = EnvState(
            base_pid=PIDState(pid.kp, pid.ki, pid.kd, pid.integ, pid.e_prev),
            lead_surface=np.zeros((n_envs, self._history_length())),  # w + r under the lead
            costs=np.zeros((n_envs, 3)), term=np.zeros(n_envs, dtype=np.int64),
            forces_req=np.zeros(self.n), obs_e_prev=self.e_prev)
        self._all = np.ones(n_envs, dtype=bool)
        self._nones: list[str | None] = [None] * n_envs
        self._obs = np.zeros((n_envs, obs_size(cfg)), dtype=np.float32)
        self._kernels = self._specialize()

    def _sensor_lag(self, speed: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        """Steps (B, n), not rounded, from the frontmost sensor's reading of a point to bogie
        i's arrival there: ``(offset_0 - offset_i + lookahead) / (v dt)``."""
        reach = float(offsets[0]) - np.asarray(offsets, dtype=float) + float(self.cfg.lookahead)
        return reach[None, :] / (np.asarray(speed, dtype=float)[:, None] * self.cfg.dt)

    def _specialize(self) -> tuple:
        """Entry points of the compiled step and observation for this core's argument types."""
        step = specialize(env_step.env_step, self.operator, self.sim.state, self.sim.scratch,
                          self.state, np.zeros((self.B, self.n)), self._all)
        obs = (specialize(env_step.sensor_obs, self.obs_operator, self.sim.state, self.state,
                          self._obs) if self.cfg.obs_mode == "sensors" else None)
        return step, obs

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["_kernels"]  # compiled entry points do not pickle; resolved again on load
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._kernels = self._specialize()

    def _history_length(self) -> int:
        """Steps of the longest passage (slowest speed of the range) + 2."""
        cfg = self.cfg
        slowest = cfg.speed_range[0]
        return math.ceil((cfg.tube.length + cfg.pod.wheelbase) / (slowest * cfg.dt) - 1e-9) + 2

    @property
    def episode_env_steps(self) -> int:
        """Env steps of a full passage: ``ceil(traverse physics steps / frame_skip)``."""
        return -(-self.episode_steps // int(self.cfg.frame_skip))

    @property
    def speeds(self) -> np.ndarray:
        """Speed of each pod's episode [m/s], shape (B,)."""
        return self.pods.speed

    @property
    def lead_surface(self) -> np.ndarray:
        """Surface elevation read by the frontmost sensor at each step [m], shape (B, H): under
        the lead bogie (``lookahead = 0``) or ``lookahead`` ahead of it."""
        return self.state.lead_surface

    # ------------------------------------------------------------------ reset
    def reset(self, index: int, rng: np.random.Generator, guideway: str | None = None,
              profile: GuidewayProfile | None = None) -> None:
        """New episode for pod ``index``: with ``randomize``, its parameters drawn from ``rng``
        first (:meth:`_randomize`); then a guideway drawn from ``rng`` (``guideway`` overrides
        the configured spectrum) or the given surface ``profile``
        (:meth:`EnvConfig.surface_seen`)."""
        kind = self.cfg.guideway if guideway is None else guideway
        sim = self.sim
        st = sim.state
        n_prof = st.profiles.shape[1]
        x0, dx = sim.operator.profile_x0, sim.operator.profile_dx
        pod_model = self._randomize(index, rng) if self.cfg.randomize else None
        speed = float(self.pods.speed[index])
        if profile is not None:
            if not isinstance(profile, GuidewayProfile):
                raise ParameterError(f"profile={type(profile).__name__} is invalid: allowed is "
                                     "a hyperloop_env.guideway.GuidewayProfile")
            prof = self.cfg.surface_seen(profile, x0, dx, n_prof, speed)
        elif kind == "smooth":
            prof = None
        else:
            spec = self.spec if (guideway is None and self.spec is not None
                                 and speed == self.cfg.speed) else \
                self.cfg.guideway_spec(kind, speed)
            prof = spec.generate(x0, x0 + dx * (n_prof - 1), rng).values[:n_prof]
        sim.reset(index, prof, pod_model=pod_model, speed=speed)
        self.env_steps[index] = 0
        self.e_prev[index] = st.gap_error[index]
        self.w_prev[index] = 0.0
        self.last_costs[index] = 0.0
        self.state.lead_surface[index] = 0.0
        self.state.lead_surface[index, 0] = env_step.front_surface(
            sim.operator, st, index, self.cfg.lookahead)
        self.state.term[index] = env_step.TERM_NONE
        if self.residual:  # integral preloaded with the forces holding the pod at rest
            self.base_pid.reset(index, preload=st.forces[index])

    def _randomize(self, index: int, rng: np.random.Generator) -> PodModel:
        """Draw pod ``index``'s parameters (:mod:`.randomization`) and install its operator."""
        cfg = self.cfg
        values = randomization.draw(cfg.randomize, rng)
        pod, speed = randomization.apply(cfg.pod, cfg.speed, values)
        model = PodModel(pod)
        op = model.newmark_operator(self.sim.constants)
        pods = self.pods
        pods.factor[index], pods.mass[index] = op.factor, op.mass
        pods.damping[index], pods.gravity[index] = op.damping, op.gravity
        pods.speed[index] = speed
        self.f_static_b[index] = pod.static_magnet_forces
        self.df_b[index] = cfg.action_scale * self.f_static_b[index]
        pods.force_max[index] = (cfg.force_max if cfg.force_max is not None
                                 else 3.0 * float(self.f_static_b[index].max()))
        self.traverse[index] = math.ceil((cfg.tube.length + pod.wheelbase)
                                         / (speed * cfg.dt) - 1e-9)
        off = pod.offsets
        self.lag_steps[index] = np.rint((off[0] - off) / (speed * cfg.dt)).astype(np.int64)
        self.sensor_lag[index] = self._sensor_lag(np.array([speed]), off)[0]
        self.draws[index] = values
        return model

    # ------------------------------------------------------------------ step
    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """Advance the (active) pods one env step; returns the cost terms (B, 3)."""
        a = np.ascontiguousarray(actions, dtype=float).reshape(self.B, self.n)
        if active is None:
            act = self._all
            finite = np.isfinite(a).all()
        else:
            act = np.ascontiguousarray(active, dtype=bool)
            finite = np.isfinite(a[act]).all()
        if not finite:
            bad = a[act][~np.isfinite(a[act])][0]
            raise ValueError(f"action contains {bad}: allowed range is finite values in [-1, 1]")
        self._advance(a, act)
        costs = self.state.costs
        if active is None:
            self.env_steps += 1
            self.last_costs = costs.copy()
        else:
            self.env_steps[act] += 1
            self.last_costs = np.where(act[:, None], costs, self.last_costs)
        return costs

    def _advance(self, actions: np.ndarray, active: np.ndarray) -> None:
        """The compiled env step (the hook an actuator stage replaces); actions (B, n)."""
        self._kernels[0](self.operator, self.sim.state, self.sim.scratch, self.state, actions,
                         active)

    def _actuator_obs(self, obs: np.ndarray) -> None:
        """Write the actuator's sensor channels into ``obs`` (B, d) in place (none here)."""

    def status(self) -> tuple[np.ndarray, np.ndarray, list[str | None], list[str | None]]:
        """(terminated, truncated, termination reasons, truncation reasons) per pod."""
        term_codes = self.state.term
        term = term_codes != env_step.TERM_NONE
        left = self.sim.state.steps >= self.traverse
        if self.max_env_steps is not None:
            trunc = ~term & (left | (self.env_steps >= self.max_env_steps))
        else:
            trunc = ~term & left
        if not (term.any() or trunc.any()):
            return term, trunc, self._nones, self._nones
        treason = [_TERM_REASONS[c] for c in term_codes]
        ureason = [("left_tube" if left[b] else "time_limit") if trunc[b] else None
                   for b in range(self.B)]
        return term, trunc, treason, ureason

    # ------------------------------------------------------------------ observation
    def observe(self, rngs: list[np.random.Generator] | None) -> np.ndarray:
        """Scaled, clipped float32 observations (B, obs_size); updates the rate memories.

        ``rngs`` (one generator per pod) draw the sensor noise, if any.
        """
        cfg = self.cfg
        sim = self.sim
        st = sim.state
        n = self.n
        if cfg.obs_mode == "sensors":
            obs = self._obs
            self._kernels[1](self.obs_operator, st, self.state, obs)
            self._actuator_obs(obs)
            obs = obs.copy()
        else:
            dt_obs = self.obs_operator.dt_obs
            e = st.gap_error
            e_rate = (e - self.e_prev) / dt_obs
            w = st.tube_under_bogie
            w_rate = (w - self.w_prev) / dt_obs
            xb = (sim.x_start + self.speeds[:, None] * cfg.dt * st.steps[:, None]
                  + cfg.pod.offsets[None, :])
            grid_x = sim.profile_grid_x()
            ahead = self.speeds * cfg.dt * cfg.preview_steps
            r = np.stack([np.interp(xb[b], grid_x, st.profiles[b]) for b in range(self.B)])
            r_ahead = np.stack([np.interp(xb[b] + ahead[b], grid_x, st.profiles[b])
                                for b in range(self.B)])
            zsc = np.r_[np.full(n, GAP_SCALE), GAP_SCALE * 100, 1e-4]
            vsc = np.r_[np.full(n, GAP_RATE_SCALE), GAP_RATE_SCALE, PITCH_RATE_SCALE]
            parts = [st.z / zsc, st.zd / vsc, e / GAP_SCALE, e_rate / GAP_RATE_SCALE,
                     w / GAP_SCALE, w_rate / GAP_RATE_SCALE, (r_ahead - r) / GAP_SCALE]
            self.w_prev[:] = w
            self.e_prev[:] = e
            obs = np.nan_to_num(np.concatenate(parts, axis=1), nan=0.0, posinf=OBS_CLIP,
                                neginf=-OBS_CLIP)
            obs = np.clip(obs, -OBS_CLIP, OBS_CLIP).astype(np.float32)
        if cfg.sensor_noise > 0 and rngs is not None:
            noise = np.stack([r.standard_normal(obs.shape[1]) for r in rngs])
            obs = np.clip(obs + cfg.sensor_noise * noise, -OBS_CLIP, OBS_CLIP).astype(np.float32)
        return obs

    def batch_info(self, term_reasons: list[str | None], trunc_reasons: list[str | None]) -> dict:
        """Per-pod info as arrays over the batch (Gymnasium's vector-env convention).

        Keys: ``reward_gap``, ``reward_acc``, ``reward_effort`` (B,), ``step`` (B,), ``t`` [s],
        ``x_lead`` [m], ``gap_error_m`` (B, n), ``forces_n`` (B, n), ``body_acc_mps2`` (B,),
        ``termination_reason``, ``truncation_reason`` (object arrays, ``None`` if none).
        """
        c = self.last_costs
        sim = self.sim
        st = sim.state
        steps = st.steps.copy()
        extra = {}
        if self.cfg.randomize:
            extra["randomization"] = {k: np.array([d[k] for d in self.draws])
                                      for k, _, _ in self.cfg.randomize}
        if self.cfg.preview == "measured":
            extra["preview_reach_steps"] = self.sensor_lag.copy()
        return extra | {
            "reward_gap": -c[:, 0],
            "reward_acc": -c[:, 1],
            "reward_effort": -c[:, 2],
            "step": steps,
            "t": steps * self.cfg.dt,
            "x_lead": sim.x_start + self.speeds * self.cfg.dt * steps + self.lag_offset0,
            "gap_error_m": st.gap_error.copy(),
            "forces_n": st.forces.copy(),
            "body_acc_mps2": st.zdd[:, self.n].copy(),
            "termination_reason": np.array(term_reasons, dtype=object),
            "truncation_reason": np.array(trunc_reasons, dtype=object),
        }

    def info(self, b: int, term_reason: str | None, trunc_reason: str | None) -> dict:
        """Info of pod ``b`` (single-env form of :meth:`batch_info`)."""
        c = self.last_costs[b]
        sim = self.sim
        st = sim.state
        return {
            "reward_gap": -float(c[0]),
            "reward_acc": -float(c[1]),
            "reward_effort": -float(c[2]),
            "step": int(st.steps[b]),
            "t": float(st.steps[b] * self.cfg.dt),
            "x_lead": float(sim.x_start + self.speeds[b] * self.cfg.dt * st.steps[b]
                            + self.lag_offset0),
            "gap_error_m": st.gap_error[b].copy(),
            "forces_n": st.forces[b].copy(),
            "body_acc_mps2": float(st.zdd[b, self.n]),
            "termination_reason": term_reason,
            "truncation_reason": trunc_reason,
        } | ({"randomization": dict(self.draws[b])} if self.cfg.randomize else {}) | (
            {"preview_reach_steps": self.sensor_lag[b].copy()}
            if self.cfg.preview == "measured" else {})
