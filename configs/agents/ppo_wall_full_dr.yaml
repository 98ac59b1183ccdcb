# ppo_wall_full.yaml trained on randomized devices (domain randomization, docs/training.md):
# the same task, action, hyperparameters and held-out users, with the drum load cell in the
# observation, but every training episode runs on a perturbed copy of rossa_loadcell drawn
# from its own seeded stream (hapticgym.envs.randomization): brake torque, coil time constant
# and rotor inertia x0.8-1.2, torque-sensor noise x0.5-2, hand impedance x0.8-1.25
# (ASSUMPTION: the users' own hand-scale spread), log-uniform.
# Why: the agent keeps the nominal device model in its transforms (observation scales,
# brake-fraction map, as the exported controller does), so on a real or calibrated device with
# other numbers its commands give other torques; training across the spread teaches a split
# that does not rely on one device's exact brake strength and coil lag.
# The evaluation env (best-model selection) and the held-out users run on the nominal device
# (device_randomization: null) so the best model is chosen on a fixed, comparable device; score
# the randomized held-out devices (every factor outside these ranges) with
# `hapticgym train --score-heldout RUN --devices 8`.
# Model selection and held-out scoring as ppo_wall_full.yaml (Z-width gate at K = 40 on
# 5-40 N·m/rad, 20 evaluation users, 200 held-out episodes; the reasons are in its comments).
# Single envs (8 x 256 steps, the same 2048-decision rollout): randomized devices need them.
# Measured (5 seeds, 200 held-out episodes on the nominal device; docs/results.md, "Trained on
# randomized devices"): -0.544 +- 0.024, every seed above constant_ratio by > 2 SE; on the 8
# held-out devices -0.629 +- 0.064. ~13-16 min a seed, two at a time.
algo: ppo
description: ppo_wall_full on randomized devices (domain randomization over brake, coil, rotor, sensor noise, hand)
env:
  id: hapticgym/HybridWall-v0
  n_envs: 8
  kwargs:
    preset: rossa_loadcell
    stiffness_range: [15.0, 50.0]
    user: {press_torque: [0.05, 0.08], release_time: [0.15, 0.4], hand_scale: [0.85, 1.15]}
    device_randomization:
      brake_torque: [0.8, 1.2]
      coil_time_constant: [0.8, 1.2]
      inertia: [0.8, 1.2]
      sensor_noise: [0.5, 2.0]
      hand_impedance: [0.8, 1.25]
algo_kwargs:
  learning_rate: 3.0e-4
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
policy_kwargs: {net_arch: [128, 128], activation_fn: tanh, log_std_init: -1.0}
wrappers:
  action: {mode: brake_fraction, motor: contact_residual, residual_scale: 0.2}
  action_repeat: 5
  scale_obs: true
  history: 4
train: {total_timesteps: 600000, seed: 0, checkpoint_freq: 50000, progress_bar: true}
eval: {freq: 50000, episodes: 20, seed: 100000, zwidth_gate: 40.0,
       zwidth_stiffness: [5.0, 10.0, 20.0, 40.0], env_kwargs: {device_randomization: null}}
heldout:
  episodes: 200
  seed: 900000
  env_kwargs:
    device_randomization: null
    stiffness_range: [50.0, 80.0]
    user: {press_torque: [0.08, 0.10], release_time: [0.08, 0.15], hand_scale: [1.15, 1.3]}
