# SAC on the full task (same env, wrappers and held-out set as ppo_wall_full.yaml), for the
# off-policy family. Off-policy reuses each transition many times: better sample efficiency
# than PPO, but ~5x slower per env step on one CPU core (one gradient step per decision).
# Hyperparameters, and why:
#  - action_repeat 5 + history 4: as ppo_wall_full (5 ms decisions, 20 ms of history).
#  - gamma 0.98: ~50 decisions = 0.25 s horizon, the brake coil's time constant (0.2 s,
#    Load-cell paper beta = 5); longer horizons slow critic learning with little gain here.
#  - buffer 200k (the whole run), batch 256, lr 3e-4, tau 0.005: SB3 / rl-zoo defaults.
#  - learning_starts 5000 decisions (~17 episodes): the buffer holds every phase of the
#    press/hold/release protocol before the first update.
#  - ent_coef auto_0.1: automatic entropy tuning started low: exploration noise on a torque
#    command is itself penalized (rendering error).
#  - net_arch [256, 256] relu: SB3's SAC default.
algo: sac
description: SAC, brake fraction + residual motor, stiff walls (off-policy family)
env:
  id: hapticgym/HybridWall-v0
  kwargs:
    preset: rossa_loadcell
    stiffness_range: [15.0, 50.0]
    user: {press_torque: [0.05, 0.08], release_time: [0.15, 0.4], hand_scale: [0.85, 1.15]}
algo_kwargs:
  learning_rate: 3.0e-4
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.98
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto_0.1
policy_kwargs: {net_arch: [256, 256], activation_fn: relu}
wrappers:
  action: {mode: brake_fraction, motor: residual, residual_scale: 0.2}
  action_repeat: 5
  scale_obs: true
  history: 4
train: {total_timesteps: 100000, seed: 0, checkpoint_freq: 20000, progress_bar: true}
eval: {freq: 20000, episodes: 10, seed: 100000}
heldout:
  episodes: 30
  seed: 900000
  env_kwargs:
    stiffness_range: [50.0, 80.0]
    user: {press_torque: [0.08, 0.10], release_time: [0.08, 0.15], hand_scale: [1.15, 1.3]}
