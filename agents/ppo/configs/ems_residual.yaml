# PPO residual policy on HyperloopEMS-v0: the action corrects the force demand of the in-kernel
# cascade (retuned PID with its derivative capped by the coil's force slew, EMSConfig.base_pid_gains ->
# closed-form inverse force law -> 100 Hz PI current loop on the coil
# voltage); irregular German-low guideways.
# Train:  hyperloop train --config agents/ppo/configs/ems_residual.yaml --run-dir runs/ppo_ems
env_id: HyperloopEMS-v0
algo: PPO
policy: MlpPolicy
seed: 0
n_envs: 16
total_timesteps: 2000000
env:
  n_spans: 12            # 1,464 steps per episode; the scorecard runs the full 45 spans
  action_mode: residual  # force demand = retuned PID + action * action_scale * static share
  action_scale: 0.5
vecnormalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  gamma: 0.99
algo_kwargs:
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [128, 128]
    log_std_init: -2.0
eval:
  seeds: [2000, 2001, 2002, 2003]
  freq: 100000
checkpoint_freq: 200000
