# FAST config (CI): PPO learns the partition on the default wall in ~1-2 min on one core.
# Task: hapticgym/HybridWall-v0, rossa_loadcell (Load-cell paper walls K = 0.4-0.8 N·m/rad), raw
# action space (the agent must find "brake off, motor = tau_d" itself: a random policy and the
# brake-only device both score far lower, see tests/test_train_fast.py).
# Hyperparameters, and why:
#  - n_steps 1024 x 1 env, batch 256, 5 epochs: ~0.75 episode per rollout; many small updates
#    in a short budget (SB3 defaults 2048/64/10 spend the budget on few, slow updates).
#  - learning_rate 1e-3: a small tanh MLP on scaled observations tolerates it and learns the
#    linear motor = tau_d map within ~20k steps.
#  - gamma 0.95 (~20 ticks = 20 ms horizon): the partition is a near-instantaneous choice;
#    a long horizon only adds variance here.
#  - log_std_init -1 (std 0.37): exploration noise on the 1 kHz command is itself penalized
#    (rendering error), so start with less of it.
#  - net_arch [64, 64] tanh: SB3's default size, enough for a near-linear map.
algo: ppo
description: fast CI config — PPO, raw actions, default HybridWall-v0
env:
  id: hapticgym/HybridWall-v0
  kwargs: {preset: rossa_loadcell, sensor_noise: false}
algo_kwargs:
  learning_rate: 1.0e-3
  n_steps: 512
  batch_size: 128
  n_epochs: 5
  gamma: 0.98
  gae_lambda: 0.95
  ent_coef: 0.0
policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
wrappers: {action: {mode: brake_fraction, motor: complement}, scale_obs: true, history: 1, action_repeat: 10}
train: {total_timesteps: 16384, seed: 0, checkpoint_freq: 4096, progress_bar: true}
eval: {freq: 4096, episodes: 3, seed: 100000, zwidth_freq: 8192, zwidth_stiffness: [5.0, 20.0, 80.0]}
