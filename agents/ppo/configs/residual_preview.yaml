# PPO residual policy on lqr-preview (the shipped ``ppo``): the action corrects the forces of
# the preview LQ controller (baselines/lqr_preview.py), whose sensors the policy shares: the
# measured preview with a 3 m forward gap sensor at the nose (lookahead, a hardware
# assumption; Hyperloop-v0 docstring). The base acts every 1 ms step; the policy decides every
# 10 steps (residual.hold; agents/common/residual.py), so timesteps, n_steps and the
# frequencies below count decisions (10 env steps each). Actor shared across bogies (each
# bogie: its gap, rate, acceleration and its 78 preview channels); irregular German-low
# guideways.
# Train:  hyperloop train --config residual_preview --run-dir runs/ppo_preview
algo: PPO
policy: BogieSharedPolicy
seed: 0
n_envs: 16
total_timesteps: 2000000   # decisions = 20 M env steps
env:
  n_spans: 12            # 1,467 env steps per episode; the scorecard runs the full 45 spans
  action_mode: direct    # the base controller commands whole forces
  preview: measured
  lookahead: 3.0         # m: the forward sensor lqr-preview uses in the scorecard
residual:
  base: lqr-preview
  scale: 0.25            # residual 1 = 0.25 x the direct action = 0.5 x static share
  hold: 10               # env steps per decision (100 Hz)
vecnormalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  gamma: 0.95
algo_kwargs:
  n_steps: 512          # 8,192 decisions per update: a residual's effect is small
  batch_size: 2048       # against the guideway's, so large batches
  n_epochs: 5
  learning_rate: 0.00005 # small steps: faster rates drifted off the base (see README)
  gamma: 0.95            # per decision: a 0.2 s horizon
  gae_lambda: 0.9
  clip_range: 0.1
  target_kl: 0.01        # stop an update's epochs early past this KL
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    actor_hidden: [64, 64]
    critic_hidden: [256, 256]
    log_std_init: -1.5
eval:
  seeds: [2000, 2001, 2002, 2003]
  freq: 40000
checkpoint_freq: 40000
