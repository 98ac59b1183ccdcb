# FULL config: the designated result with the load cell (brake_torque in the observation).
# Why this design (5 seeds each, 200 held-out episodes, on the relative rendering reward;
# docs/results.md, "ppo_wall_full"): with the brake fraction + residual motor action every seed
# returns above constant_ratio, the best baseline on the return, by more than two standard
# errors; PPO rescaling the delta-F partitioner's brake (ppo_wall_full_deltaF.yaml) keeps
# delta-F's rendering and Z-width but returns below constant_ratio in every seed.
# PPO learns the partition on STIFF walls of the rossa_loadcell
# device (Load-cell paper) where the motor alone starts to oscillate (K >= ~20 N·m/rad at 1 kHz) and
# the published hybrids pay with stiction and brake chatter.
# Training distribution: K log-U(15, 50) N·m/rad, press 0.05-0.08 N·m, release 0.15-0.4 s,
# hand impedance x0.85-1.15. The held-out set (section `heldout`) is disjoint in all four:
# K 50-80 N·m/rad, press 0.08-0.10 N·m, faster releases 0.08-0.15 s, hand x1.15-1.3.
# Model selection (best_model.zip) uses the TRAINING distribution with its own seeds (eval),
# never the held-out set.
# Action: brake fraction of |tau_d| + a residual motor torque (wrappers.py): the agent decides
# how much of the desired torque the brake takes (f in [0, 1]; 0 = motor only) and may add
# up to ±20 % of the motor's peak torque (damping / stiction compensation).
# Hyperparameters, and why:
#  - action_repeat 5 (5 ms decisions at 1 kHz): the brake coil lags 0.2 s (Load-cell paper beta = 5),
#    so a decision matters for ~40 decisions; gamma 0.99 gives a ~0.5 s horizon at this rate.
#  - history 4 (20 ms): the force drop that announces a release (Load-cell paper δF) is a change
#    over time, not visible in one sample.
#  - n_steps 2048 (64 envs x 32), batch 256, 10 epochs, lr 3e-4: SB3/rl-zoo defaults for continuous control;
#    2048 decisions = ~7 episodes per rollout, enough to average over users.
#  - log_std_init -1: exploration noise on the torque command is itself penalized.
#  - net_arch [128, 128] tanh: 4 x 8 inputs; twice SB3's default width for the history.
#  - motor contact_residual: the motor residual acts only while tau_d != 0. With a residual
#    in free space too, the seed-0 policies of this config and of ppo_wall_light pushed back at
#    the approaching hand (5-7 mN·m against the held-out users' ~9 mN·m approach torque), so
#    the handle reached the wall 75-350 ms later and slower, and every seed of SAC, TD3, TQC
#    and RecurrentPPO on this task did the same (2-10 mN·m; SAC held the hand off until the
#    approach timed out). A real user keeps the speed they mean and feels the drag; the
#    reward charges it before the first contact (docs/results.md, "A reward that paid for holding the hand back").
# Changes for robustness across seeds (diagnosis of ppo_wall_light on the Verlet
# physics, seeds 0 and 1, 600 k steps; results: docs/results.md, agents on held-out users):
#  - eval.zwidth_gate 40 on zwidth_stiffness [5, 10, 20, 40]: model selection only among
#    evaluations whose policy holds every wall up to K = 40 N·m/rad (inside the training range)
#    stably in the Z-width tests. Why: on the training walls (K 15-50) the grip's damping keeps
#    a motor-dominated split stable enough to score best (seed 0 drifted to it after 450 k
#    steps: score -0.15 vs -0.35 for its hybrid split at 200-400 k), so best_model.zip was a
#    split that buzzes (hf_share 99.9 %) and diverges on 77 % of the stiffer held-out walls
#    (max stable K 20). The return saw that only through the rendering error; its vibration
#    term (the rendered torque's rate) now charges a buzzing split, and the Z-width hold test
#    still rejects one without looking at the held-out set. The probe runs only for a would-be
#    best (~10 s each).
#  - eval.episodes 20 (was 10): the selection compares scores that differ by ~0.05; 10 users
#    were too few to rank them.
#  - env.batched, n_envs 64, n_steps 32 (rollout still 2048 decisions): the batched engine
#    (docs/batched.md), 6.2x the single env's agent steps/s on one core (benchmarks/
#    bench_train.py: 607 vs 3758 steps/s), so a 600 k-step run takes ~3 min, not ~16.
algo: ppo
description: full result — PPO, brake fraction + residual motor, load cell, stiff walls, held-out users
env:
  id: hapticgym/HybridWall-v0
  batched: true
  n_envs: 64
  kwargs:
    preset: rossa_loadcell
    stiffness_range: [15.0, 50.0]
    user: {press_torque: [0.05, 0.08], release_time: [0.15, 0.4], hand_scale: [0.85, 1.15]}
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
  action_repeat: 5
  scale_obs: true
  history: 4
train: {total_timesteps: 600000, seed: 0, checkpoint_freq: 50000, progress_bar: true}
eval: {freq: 50000, episodes: 20, seed: 100000, zwidth_gate: 40.0,
       zwidth_stiffness: [5.0, 10.0, 20.0, 40.0]}
# heldout.episodes 200: on this set two good partitioners differ by ~0.01-0.1 in return, while
# their per-episode difference spreads by ~0.1 (one brake transition costs 0.1): 30 episodes
# give a standard error of ~0.02 on it, 200 give ~0.008 (docs/results.md, "Paired over the
# same users").
heldout:
  episodes: 200
  seed: 900000
  env_kwargs:
    stiffness_range: [50.0, 80.0]
    user: {press_torque: [0.08, 0.10], release_time: [0.08, 0.15], hand_scale: [1.15, 1.3]}
