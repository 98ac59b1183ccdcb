# TD3 on the designated full task: the same env, action, budget, model selection and
# held-out set as ppo_wall_full_deltaF.yaml (PPO rescaling the delta-F partitioner's brake request by
# (1 + 0.3 a0); see that file for why this action), for the algorithm comparison in
# docs/results.md. Off-policy, deterministic actor (Fujimoto et al. 2018).
# Hyperparameters, and why:
#  - wrappers, total_timesteps 300 k, eval (zwidth gate 160), heldout: as ppo_wall_full_deltaF, so
#    the rows compare algorithms, nothing else.
#  - env.batched, n_envs 8, train_freq 1, gradient_steps 1: one gradient step per 8
#    decisions, 37.5 k in all (PPO's run makes 11.7 k of the same batch size). One gradient
#    step per decision (SB3's default) costs ~7 ms each on one core of this machine
#    (net [128, 128], batch 256; measured): 300 k of them would be ~35 min a seed; this
#    budget keeps a seed at ~5-10 min.
#  - gamma 0.99: as ppo_wall_full_deltaF (~0.5 s horizon; the brake coil lags 0.2 s,
#    Load-cell paper beta = 5).
#  - buffer 300 k (the whole run), batch 256, lr 3e-4, tau 0.005: SB3 / rl-zoo defaults.
#  - learning_starts 5000 decisions (~17 episodes): the buffer holds every phase of the
#    press/hold/release protocol before the first update.
#  - net_arch [128, 128] relu: the width of ppo_wall_full_deltaF's network; half SB3's default,
#    half the cost per gradient step.
#  - Gaussian action noise sigma 0.1 (a brake rescaling of +-3 %): exploration noise on a
#    torque command is itself penalized (rendering error).
#  - policy_delay 2, target noise 0.2 / clip 0.5: the TD3 paper's defaults, as in SB3.
algo: td3
description: TD3 rescaling the delta-F partitioner's brake, stiff walls (algorithm comparison)
env:
  id: hapticgym/HybridWall-v0
  batched: true
  n_envs: 8
  kwargs:
    preset: rossa_loadcell
    stiffness_range: [15.0, 50.0]
    user: {press_torque: [0.05, 0.08], release_time: [0.15, 0.4], hand_scale: [0.85, 1.15]}
algo_kwargs:
  learning_rate: 3.0e-4
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  action_noise: normal
  action_noise_sigma: 0.1
policy_kwargs: {net_arch: [128, 128], activation_fn: relu}
wrappers:
  action: {mode: baseline_residual, baseline: loadcell_deltaF, residual_form: relative,
           residual_scale: 0.3, residual_motor_scale: 0.0}
  action_repeat: 5
  scale_obs: true
  history: 4
train: {total_timesteps: 300000, seed: 0, checkpoint_freq: 50000, progress_bar: true}
eval: {freq: 50000, episodes: 20, seed: 100000, zwidth_gate: 160.0,
       zwidth_stiffness: [20.0, 80.0, 160.0]}
heldout:
  episodes: 30
  seed: 900000
  env_kwargs:
    stiffness_range: [50.0, 80.0]
    user: {press_torque: [0.08, 0.10], release_time: [0.08, 0.15], hand_scale: [1.15, 1.3]}
