# Variant of ppo_wall_full.yaml with reward shaping against vibration (wrappers.py
# VibrationPenalty, weight 0.01): the first full run (ppo_wall_full) rendered the held-out walls
# with less stiction and chatter than the load-cell baseline but buzzed in the Z-width hold test
# (peak-to-peak 4-9 mrad > the 3 mrad threshold): the env's reward has no term for a vibrating
# handle. Weight 0.01: motor-only then pays ~0.6-1.3 per episode at K = 15-50 N·m/rad (the size
# of the env's other terms), the load-cell baseline <= 0.4 (measured on the TRAINING
# distribution, seeds 100000-100004). best_model.zip is chosen on the same shaped objective.
# Same env, hyperparameters, training distribution and held-out set as ppo_wall_full.yaml.
# Hyperparameters, and why:
#  - action_repeat 5 (5 ms decisions at 1 kHz): the brake coil lags 0.2 s (Load-cell paper beta = 5),
#    so a decision matters for ~40 decisions; gamma 0.99 gives a ~0.5 s horizon at this rate.
#  - history 4 (20 ms): the force drop that announces a release (Load-cell paper δF) is a change
#    over time, not visible in one sample.
#  - n_steps 2048, batch 256, 10 epochs, lr 3e-4: SB3/rl-zoo defaults for continuous control;
#    2048 decisions = ~7 episodes per rollout, enough to average over users.
#  - log_std_init -1: exploration noise on the torque command is itself penalized.
#  - net_arch [128, 128] tanh: 4 x 8 inputs; twice SB3's default width for the history.
algo: ppo
description: PPO + vibration penalty, brake fraction + residual motor, stiff walls, held-out users
env:
  id: hapticgym/HybridWall-v0
  kwargs:
    preset: rossa_loadcell
    stiffness_range: [15.0, 50.0]
    user: {press_torque: [0.05, 0.08], release_time: [0.15, 0.4], hand_scale: [0.85, 1.15]}
algo_kwargs:
  learning_rate: 3.0e-4
  n_steps: 2048
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
policy_kwargs: {net_arch: [128, 128], activation_fn: tanh, log_std_init: -1.0}
wrappers:
  action: {mode: brake_fraction, motor: residual, residual_scale: 0.2}
  vibration_penalty: 0.01
  action_repeat: 5
  scale_obs: true
  history: 4
train: {total_timesteps: 600000, seed: 0, checkpoint_freq: 50000, progress_bar: true}
eval: {freq: 50000, episodes: 10, seed: 100000}
heldout:
  episodes: 30
  seed: 900000
  env_kwargs:
    stiffness_range: [50.0, 80.0]
    user: {press_torque: [0.08, 0.10], release_time: [0.08, 0.15], hand_scale: [1.15, 1.3]}
