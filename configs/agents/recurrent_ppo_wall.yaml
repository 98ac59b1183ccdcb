# RecurrentPPO (sb3-contrib) on the full task (same env and held-out set as
# ppo_wall_full.yaml): an LSTM replaces the 4-frame history, so the policy can integrate the
# press/hold phase it is in (what the load-cell baseline does with its delta-F window).
# Hyperparameters, and why:
#  - action_repeat 5 (5 ms decisions at 1 kHz): the brake coil lags 0.2 s (Load-cell paper beta = 5),
#    so a decision matters for ~40 decisions; gamma 0.99 gives a ~0.5 s horizon at this rate.
#  - history 1 + LSTM 64 units: the recurrent state carries the past instead of the stack.
#  - batch 256, 10 epochs, lr 3e-4: SB3/rl-zoo defaults for continuous control.
#  - log_std_init -1: exploration noise on the torque command is itself penalized.
#  - net_arch [64] tanh after the LSTM; n_steps 1024 (BPTT over 1024 decisions per env).
algo: recurrent_ppo
description: RecurrentPPO (LSTM), brake fraction + residual motor, stiff walls, held-out users
env:
  id: hapticgym/HybridWall-v0
  kwargs:
    preset: rossa_loadcell
    stiffness_range: [15.0, 50.0]
    user: {press_torque: [0.05, 0.08], release_time: [0.15, 0.4], hand_scale: [0.85, 1.15]}
algo_kwargs:
  learning_rate: 3.0e-4
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
policy_kwargs: {net_arch: [64], activation_fn: tanh, log_std_init: -1.0, lstm_hidden_size: 64}
wrappers:
  action: {mode: brake_fraction, motor: residual, residual_scale: 0.2}
  action_repeat: 5
  scale_obs: true
  history: 1
train: {total_timesteps: 300000, seed: 0, checkpoint_freq: 50000, progress_bar: true}
eval: {freq: 50000, episodes: 10, seed: 100000}
heldout:
  episodes: 30
  seed: 900000
  env_kwargs:
    stiffness_range: [50.0, 80.0]
    user: {press_torque: [0.08, 0.10], release_time: [0.08, 0.15], hand_scale: [1.15, 1.3]}
