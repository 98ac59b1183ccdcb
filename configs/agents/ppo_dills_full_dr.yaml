# ppo_dills_full.yaml trained on randomized devices (domain randomization, docs/training.md):
# the same task, action (brake share, motor on the measured brake torque, feasibility gate),
# hyperparameters, selection and held-out users, but every training episode runs on a perturbed
# copy of dills_particle drawn from its own seeded stream (hapticgym.envs.randomization): brake
# torque, coil time constant and rotor inertia x0.8-1.2, torque-sensor noise x0.5-2, hand
# impedance x0.8-1.25 (ASSUMPTION: the users' own hand-scale spread), log-uniform.
# Why: the agent keeps the nominal device model in its transforms (observation scales, the
# brake-fraction map), so on a device with other numbers its commands give other torques;
# training across the spread teaches a split that does not rely on one brake's strength and
# coil lag. The evaluation env (best-model selection) and the held-out users run on the nominal
# device (device_randomization: null); score the held-out devices (every factor outside these
# ranges) with `hapticgym train --score-heldout RUN... --devices 8`.
# Single envs, not the batched engine (it steps one device model per batch): 8 envs x 256
# steps keep ppo_dills_full's rollout of 2048 decisions and its minibatch of 256.
algo: ppo
description: ppo_dills_full on randomized devices (domain randomization over brake, coil, rotor, sensor noise, hand)
env:
  id: hapticgym/HybridWall-v0
  n_envs: 8
  kwargs:
    preset: dills_particle
    stiffness_range: [40.0, 158.0]
    user: {press_torque: [0.48, 0.76], release_time: [0.15, 0.4], hand_scale: [0.85, 1.15]}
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
  action: {mode: brake_fraction, measured_brake: true, brake_gate: feasible}
  action_repeat: 25
  scale_obs: true
  history: 4
train: {total_timesteps: 300000, seed: 0, checkpoint_freq: 50000, progress_bar: true}
eval: {freq: 50000, episodes: 20, seed: 100000, zwidth_gate: 160.0,
       zwidth_stiffness: [40.0, 160.0], env_kwargs: {device_randomization: null}}
heldout:
  episodes: 30
  seed: 900000
  env_kwargs:
    device_randomization: null
    stiffness_range: [158.0, 320.0]
    user: {press_torque: [0.76, 0.95], release_time: [0.08, 0.15], hand_scale: [1.15, 1.3]}
