# RecurrentPPO (sb3-contrib) on the designated full task: the same env, action (brake share of
# |tau_d| + a residual motor torque while tau_d != 0), sensors (load cell), budget, model selection and held-out
# set as ppo_wall_full.yaml, with an LSTM in place of the 4-frame history, so the policy can
# integrate the press/hold phase it is in (what the load-cell baseline does with its delta-F
# window). For the algorithm comparison in docs/results.md.
# Hyperparameters, and why:
#  - wrappers (but history), total_timesteps 600 k, eval (Z-width gate 40), heldout (200
#    episodes): as ppo_wall_full, so the rows compare algorithms, nothing else.
#  - history 1 + LSTM 64 units: the recurrent state carries the past instead of the stack.
#  - env.batched, n_envs 16 x n_steps 128: 2048 decisions a rollout as ppo_wall_full, with
#    sequences of 128 decisions (0.64 s, about a press) for backpropagation through time.
#  - batch 256, 10 epochs, lr 3e-4, gamma 0.99, gae 0.95, log_std_init -1: as ppo_wall_full.
#  - net_arch [64] tanh after the LSTM: the LSTM's 64 units are the feature layer.
algo: recurrent_ppo
description: RecurrentPPO (LSTM), brake fraction + residual motor, load cell, stiff walls (algorithm comparison)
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
  n_steps: 128
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
policy_kwargs: {net_arch: [64], activation_fn: tanh, log_std_init: -1.0, lstm_hidden_size: 64}
wrappers:
  action: {mode: brake_fraction, motor: contact_residual, residual_scale: 0.2}
  action_repeat: 5
  scale_obs: true
  history: 1
train: {total_timesteps: 600000, seed: 0, checkpoint_freq: 50000, progress_bar: true}
eval: {freq: 50000, episodes: 20, seed: 100000, zwidth_gate: 40.0,
       zwidth_stiffness: [5.0, 10.0, 20.0, 40.0]}
heldout:
  episodes: 200
  seed: 900000
  env_kwargs:
    stiffness_range: [50.0, 80.0]
    user: {press_torque: [0.08, 0.10], release_time: [0.08, 0.15], hand_scale: [1.15, 1.3]}
