# TD3 on the designated full task: the same env, action (brake share of |tau_d| +
# a residual motor torque of up to 20 % of the motor's peak while tau_d != 0), sensors (load cell),
# budget, model selection and held-out set as ppo_wall_full.yaml (see that file for why
# this action), for the algorithm comparison in docs/results.md.
# Hyperparameters, and why:
#  - wrappers, total_timesteps 600 k, eval (Z-width gate 40 on [5, 10, 20, 40]), heldout (200
#    episodes): as ppo_wall_full, so the rows compare algorithms, nothing else.
#  - env.batched, n_envs 16, train_freq 1, gradient_steps 1: one gradient step (batch 256) per
#    16 decisions, 37.5 k in all, against PPO's 23.4 k of the same batch size in its 600 k-step run
#    (600 k / 2048 decisions a rollout x 10 epochs x 8 minibatches). One per decision (SB3's default) would cost
#    ~7 ms each on one core of this machine (net [128, 128], batch 256; measured): 600 k of them
#    would be over an hour a seed.
#  - gamma 0.99: as ppo_wall_full (~0.5 s horizon at 5 ms decisions; the brake coil lags
#    0.2 s, Load-cell paper beta = 5).
#  - buffer 600 k (the whole run), batch 256, lr 3e-4, tau 0.005: SB3 / rl-zoo defaults.
#  - learning_starts 5000 decisions (~17 episodes): the buffer holds every phase of the
#    press/hold/release protocol before the first update.
#  - net_arch [128, 128] relu: ppo_wall_full's width.
#  - policy_delay 2, target noise 0.2 (clip 0.5): the TD3 paper's values.
#  - Gaussian exploration noise sigma 0.1 (of the [-1, 1] action): a 5 % change of the brake
#    share; larger noise on a torque command is itself penalized.
# Measured (3 seeds, 200 held-out episodes; docs/results.md, "The other algorithms on the
# designated task"): return -0.654 +- 0.138, 2 of 3 seeds above constant_ratio; the selected
# policies' training scores do not carry to the held-out users, and a second training of the
# same seeds gave -0.667 +- 0.067 (did not reproduce).
algo: td3
description: TD3, brake fraction + residual motor, load cell, stiff walls (algorithm comparison)
env:
  id: hapticgym/HybridWall-v0
  batched: true
  n_envs: 16
  kwargs:
    preset: rossa_loadcell
    stiffness_range: [15.0, 50.0]
    user: {press_torque: [0.05, 0.08], release_time: [0.15, 0.4], hand_scale: [0.85, 1.15]}
algo_kwargs:
  learning_rate: 3.0e-4
  buffer_size: 600000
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
  action: {mode: brake_fraction, motor: contact_residual, residual_scale: 0.2}
  action_repeat: 5
  scale_obs: true
  history: 4
train: {total_timesteps: 600000, seed: 0, checkpoint_freq: 50000, progress_bar: true}
eval: {freq: 50000, episodes: 20, seed: 100000, zwidth_gate: 40.0,
       zwidth_stiffness: [5.0, 10.0, 20.0, 40.0]}
heldout:
  episodes: 200
  seed: 900000
  env_kwargs:
    stiffness_range: [50.0, 80.0]
    user: {press_torque: [0.08, 0.10], release_time: [0.08, 0.15], hand_scale: [1.15, 1.3]}
