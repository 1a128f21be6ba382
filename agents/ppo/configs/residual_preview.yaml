# PPO residual policy on lqr-preview: the action corrects the forces of the preview LQ
# controller (baselines/lqr_preview.py), which the policy shares its sensors with: the
# measured preview with a 3 m forward gap sensor at the nose (lookahead, a hardware
# assumption; Hyperloop-v0 docstring). Actor shared across bogies (each bogie: its gap, rate,
# acceleration and its 78 preview channels), irregular German-low guideways.
# Train:  hyperloop train --config residual_preview --run-dir runs/ppo_preview
algo: PPO
policy: BogieSharedPolicy
seed: 0
n_envs: 16
total_timesteps: 8000000
env:
  n_spans: 12            # 1,467 steps per episode; the scorecard runs the full 45 spans
  action_mode: direct    # the base controller commands whole forces
  preview: measured
  lookahead: 3.0         # m: the forward sensor lqr-preview uses in the scorecard
residual:
  base: lqr-preview
  scale: 0.25            # residual 1 = 0.25 x the direct action = 0.5 x static share
vecnormalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  gamma: 0.99
algo_kwargs:
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  learning_rate: {linear: 0.00015}   # decays linearly to 0 over the run
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.1
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    actor_hidden: [64, 64]
    critic_hidden: [256, 256]
    log_std_init: -1.5
eval:
  seeds: [2000, 2001, 2002, 2003]
  freq: 200000
checkpoint_freq: 200000
