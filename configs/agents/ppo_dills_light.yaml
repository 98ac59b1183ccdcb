# SENSOR-LIGHT config on dills_particle (5 kHz, particle brake with Dahl hysteresis, Dills et
# al.): encoder and coil/motor currents only, no brake-torque sensor (`sensors: light`), the
# cheaper device a user without an F/T sensor builds. Same task, held-out set, selection and
# hyperparameters as ppo_dills_full.yaml (see its comments); only the action differs.
# Action (wrappers.action, brake_fraction + residual motor): a0 -> f = (a0 + 1)/2; brake
# request f |tau_d|, motor (1 - f) tau_d + a1 0.2 x the motor's peak while tau_d != 0. Why: without the brake's
# measured torque the motor cannot close the torque loop on it (ppo_dills_full.yaml), so the
# agent gets a motor correction of its own, as ppo_wall_light.yaml on rossa_loadcell; 0.2 of
# the peak (0.18 N·m) covers the Dahl loop's width around the command (Dills et al. Fig. 12:
# ~6 % of the rated torque) with room.
# The residual is off in free space (motor contact_residual): with it on, seed 0 learned to hold
# the approaching hand back with 81 mN·m against the users' ~86 mN·m approach torque, so the
# handle reached the wall 0.68 s late on average (docs/results.md, "A reward that paid for
# holding the hand back").
# No brake gate. brake_gate outward (release_distance 1 mrad: the brake request is zero once
# the encoder says the handle has moved 1 mrad out of the wall since it last moved in,
# wrappers.OutwardGate) was tried over 5 seeds and is worse: held-out return -0.631 +- 0.144
# against -0.501 +- 0.052, stuck share 0.35 +- 0.28 against 0 (three seeds hold the handle in
# the wall in half or more of the episodes), stiction impulse 1.95 +- 0.49 against 15.3 +- 7.9
# mN·m·s (docs/results.md). Put in front of this config's ungated seed-2 model after training,
# the same gate cut its stiction from 11.7 to 2.4 mN·m·s at a better return (-0.441 against
# -0.4625); trained with it, three of five seeds keep the handle in the wall (not traced).
algo: ppo
description: sensor-light PPO on dills_particle — brake share + residual motor, encoder and currents only
env:
  id: hapticgym/HybridWall-v0
  batched: true
  n_envs: 64
  kwargs:
    preset: dills_particle
    sensors: light
    stiffness_range: [40.0, 158.0]
    user: {press_torque: [0.48, 0.76], release_time: [0.15, 0.4], hand_scale: [0.85, 1.15]}
algo_kwargs:
  learning_rate: 3.0e-4
  n_steps: 32
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
policy_kwargs: {net_arch: [128, 128], activation_fn: tanh, log_std_init: -1.0}
wrappers:
  action: {mode: brake_fraction, motor: contact_residual, residual_scale: 0.2}
  action_repeat: 25
  scale_obs: true
  history: 4
train: {total_timesteps: 300000, seed: 0, checkpoint_freq: 50000, progress_bar: true}
eval: {freq: 50000, episodes: 20, seed: 100000, zwidth_gate: 160.0,
       zwidth_stiffness: [40.0, 160.0]}
heldout:
  episodes: 30
  seed: 900000
  env_kwargs:
    stiffness_range: [158.0, 320.0]
    user: {press_torque: [0.76, 0.95], release_time: [0.08, 0.15], hand_scale: [1.15, 1.3]}
