# FULL config on dills_particle (5 kHz, particle brake with Dahl hysteresis, Dills et al.):
# PPO chooses the brake's share of the desired torque; the motor renders what the brake-torque
# sensor (the device's ATI Nano43, Dills et al. §II) says is missing, as Dills et al.'s
# model-based partitioner does (baselines/dills_model_based.py, their eq. 4 with torque feedback).
# Training distribution: K log-U(40, 158) N·m/rad (5-20 N/mm at the 88.9 mm moment arm, up to
# Dills et al.'s 20 N/mm hybrid transition, §I.C), presses 0.48-0.76 N·m (ppo_wall_full's
# 0.05-0.08 N·m scaled by this brake's rating, x 1.05 / 0.11; given in N·m, the env does not
# rescale them), release 0.15-0.4 s, hand impedance x0.85-1.15. The held-out set (section
# `heldout`) is disjoint in all four: K 158-320 N·m/rad (20-40 N/mm, stiffer than the
# transition), presses 0.76-0.95 N·m (up to the motor's 0.89 N·m peak and past it), faster
# releases 0.08-0.15 s, hand x1.15-1.3. Model selection (best_model.zip) uses the TRAINING
# distribution with its own seeds (eval), never the held-out set.
# Action (wrappers.action, brake_fraction with measured_brake): a0 -> f = (a0 + 1)/2; brake
# request f |tau_d|, motor tau_d - measured brake torque, every tick. Why: the Dahl brake's
# torque lags and loops around its command (Dills et al. Fig. 3, 12), so a motor share computed
# from the command leaves the hysteresis in the rendered torque; the measured torque removes it,
# which is what makes Dills et al.'s partitioner render well (leaderboard: rendering 0.48,
# the best on this device). The agent only learns the share, the part Dills et al. set by a
# stiffness threshold.
# brake_gate feasible: every tick, the brake request is zero unless the measured brake torque
# has tau_d's sign (or is zero while the user moves against tau_d) -- Dills et al.'s passive
# partitioning (§I.B), with the sensor in place of their brake model. Why: without it the five
# seeds held the brake into the pull-out (held-out stiction impulse 12.6 +- 0.5 mN·m·s, peaks of
# 250 mN·m, five times the hybrid baselines'); weighting stiction ten times in the reward only
# brought it to 10.7. With the gate: 2.35 +- 0.03 mN·m·s, and the return rose from -0.529 +-
# 0.044 to -0.492 +- 0.031 (docs/results.md). The gate acts every tick, between the agent's 5 ms
# decisions: put in front of the ungated seed-4 model unchanged, it alone cut that model's
# stiction from 12.6 to 2.2 mN·m·s.
# Hyperparameters, and why:
#  - action_repeat 25 (5 ms decisions at 5 kHz): the same decision period and horizon as the
#    rossa_loadcell configs (gamma 0.99: ~0.5 s); the motor still closes the torque loop every
#    tick through the measured brake torque.
#  - history 4 (20 ms): a release shows as a change of tau_d over time.
#  - n_steps 32 x 64 envs, batch 256, 10 epochs, lr 3e-4: SB3/rl-zoo defaults for continuous
#    control, as ppo_wall_full.yaml.
#  - log_std_init -1.0: exploration of +-0.37 in a0, i.e. +-18 % of the brake share.
#  - 300 k steps: the same simulated time as ppo_wall_full_deltaF (1 500 s of device time).
#  - eval.zwidth_gate 160 on [40, 160] N·m/rad: selection only among evaluations whose policy
#    holds the stiffest held-out wall in the Z-width tests (dills_model_based holds it).
#  - env.batched, n_envs 64: the batched engine (docs/batched.md).
algo: ppo
description: full result on dills_particle — PPO sets the brake share, the motor closes the brake-torque loop
env:
  id: hapticgym/HybridWall-v0
  batched: true
  n_envs: 64
  kwargs:
    preset: dills_particle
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
  action: {mode: brake_fraction, measured_brake: true, brake_gate: feasible}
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
