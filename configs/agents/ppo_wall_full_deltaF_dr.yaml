# ppo_wall_full_deltaF.yaml trained on randomized devices (domain randomization, docs/training.md):
# the same task, action (delta-F's brake rescaled by (1 + 0.3 a0), delta-F's motor command),
# hyperparameters, selection and held-out users, but every training episode runs on a perturbed
# copy of rossa_loadcell drawn from its own seeded stream (hapticgym.envs.randomization): brake
# torque, coil time constant and rotor inertia x0.8-1.2, torque-sensor noise x0.5-2, hand
# impedance x0.8-1.25 (ASSUMPTION: the users' own hand-scale spread), log-uniform.
# Why: delta-F and the agent keep the nominal device in their constants (delta-F's threshold and
# brake model, the observation scales), so on a device with other numbers the same commands give
# other torques; training across the spread teaches corrections that do not rely on one brake's
# strength and coil lag. The evaluation env (best-model selection) and the held-out users run on
# the nominal device (device_randomization: null); score the held-out devices (every factor
# outside these ranges) with `hapticgym train --score-heldout RUN... --devices 8`.
# Single envs, not the batched engine (it steps one device model per batch): 8 envs x 256
# steps keep ppo_wall_full_deltaF's rollout of 2048 decisions and its minibatch of 256.
algo: ppo
description: ppo_wall_full_deltaF on randomized devices (domain randomization over brake, coil, rotor, sensor noise, hand)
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
policy_kwargs: {net_arch: [128, 128], activation_fn: tanh, log_std_init: -1.5}
wrappers:
  action: {mode: baseline_residual, baseline: loadcell_deltaF, residual_form: relative,
           residual_scale: 0.3, residual_motor_scale: 0.0}
  action_repeat: 5
  scale_obs: true
  history: 4
train: {total_timesteps: 300000, seed: 0, checkpoint_freq: 50000, progress_bar: true}
eval: {freq: 50000, episodes: 20, seed: 100000, zwidth_gate: 160.0,
       zwidth_stiffness: [20.0, 80.0, 160.0], env_kwargs: {device_randomization: null}}
# heldout.episodes 200: on this set an agent and delta-F differ by ~0.01 in return, while their
# per-episode difference spreads by ~0.1 (one brake transition costs 0.1): 30 episodes give a
# standard error of ~0.02 on it and decide "above delta-F" by chance, 200 give ~0.008
# (docs/results.md, "Paired over the same users").
heldout:
  episodes: 200
  seed: 900000
  env_kwargs:
    device_randomization: null
    stiffness_range: [50.0, 80.0]
    user: {press_torque: [0.08, 0.10], release_time: [0.08, 0.15], hand_scale: [1.15, 1.3]}
