# Resolved agent config written by `hapticgym train` (reload: --resume).
algo: sac
description: SAC, brake fraction + residual motor, load cell, stiff walls (algorithm
  comparison)
env:
  id: hapticgym/HybridWall-v0
  kwargs:
    preset: rossa_loadcell
    stiffness_range: &id001
    - 15.0
    - 50.0
    user: &id002
      press_torque:
      - 0.05
      - 0.08
      release_time:
      - 0.15
      - 0.4
      hand_scale:
      - 0.85
      - 1.15
  n_envs: 16
  batched: true
algo_kwargs:
  learning_rate: 0.0003
  lr_schedule: constant
  gamma: 0.99
  use_sde: false
  sde_sample_freq: -1
  buffer_size: 600000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto_0.1
  target_entropy: auto
policy_kwargs:
  net_arch:
  - 128
  - 128
  pi: []
  vf: []
  qf: []
  activation_fn: relu
  log_std_init: 0.0
  ortho_init: true
  n_critics: 0
  n_quantiles: 0
  lstm_hidden_size: 0
  n_lstm_layers: 0
wrappers:
  action:
    mode: brake_fraction
    baseline: loadcell_deltaF
    motor: contact_residual
    residual_scale: 0.2
    residual_motor_scale: null
    residual_brake_max: null
    residual_form: absolute
    measured_brake: false
    brake_gate: none
    release_distance: 0.001
  vibration_penalty: 0.0
  action_repeat: 5
  scale_obs: true
  history: 4
  curriculum:
    steps: 0
    start_fraction: 0.3
train:
  total_timesteps: 600000
  seed: 4
  checkpoint_freq: 50000
  keep_checkpoints: 2
  torch_threads: 1
  progress_bar: true
  log_interval: 1
eval:
  freq: 50000
  episodes: 20
  seed: 100000
  env_kwargs: {}
  zwidth_freq: 0
  zwidth_stiffness:
  - 5.0
  - 10.0
  - 20.0
  - 40.0
  zwidth_damping:
  - 0.0
  zwidth_gate: 40.0
heldout:
  env_kwargs:
    stiffness_range:
    - 50.0
    - 80.0
    user:
      press_torque:
      - 0.08
      - 0.1
      release_time:
      - 0.08
      - 0.15
      hand_scale:
      - 1.15
      - 1.3
  episodes: 200
  seed: 900000
env_id: hapticgym/HybridWall-v0
env_kwargs:
  preset: rossa_loadcell
  stiffness_range: *id001
  user: *id002
obs_fields:
- theta
- omega
- tau_d
- brake_torque
- brake_current
- motor_current
- last_brake
- last_motor
