# The delta-F residual design with the load cell, beside the designated ppo_wall_full.yaml.
# PPO learns corrections to the Load-cell paper's delta-F release detection (eq. 3-8,
# baselines/loadcell_deltaF.py), on STIFF walls of the rossa_loadcell device where the motor
# alone starts to oscillate (K >= ~20 N·m/rad at 1 kHz).
# Training distribution: K log-U(15, 50) N·m/rad, press 0.05-0.08 N·m, release 0.15-0.4 s,
# hand impedance x0.85-1.15. The held-out set (section `heldout`) is disjoint in all four:
# K 50-80 N·m/rad, press 0.08-0.10 N·m, faster releases 0.08-0.15 s, hand x1.15-1.3.
# Model selection (best_model.zip) uses the TRAINING distribution with its own seeds (eval),
# never the held-out set.
# Action (wrappers.action, residual_form relative): every tick the delta-F partitioner computes
# its brake request and motor command from the load cell; the agent's a0 rescales the brake
# request by (1 + 0.3 a0), and nothing else. Why (seed 0, 300 k steps, held-out users, 30
# episodes, on the reward whose rendering error was absolute; delta-F: return -0.446,
# rendering 0.199, stuck 0):
#  - a brake-fraction agent (ppo_wall_full.yaml) scored stuck then (5-seed stuck share
#    0.13 +- 0.16, a release metric since corrected), rendering 0.30;
#  - an additive residual on delta-F (ppo_wall_residual.yaml's form) holds a little brake where
#    delta-F released it: stuck 0.70 on the held-out users, return -0.496;
#  - rescaling (relative form) cannot hold a brake that delta-F released (a request of 0 stays 0);
#  - a motor residual, additive or multiplicative (x(1 +- 0.3)) or only weakening (x[0, 1]),
#    learned corrections that paid on the training walls (score -0.35 vs delta-F's -0.40) and
#    lost on the stiffer held-out walls: return -0.476 / -0.480 / -0.511, 7-23 % diverged. The
#    brake alone is passive: rescaling it cannot destabilize the wall (return -0.4495 / -0.4468
#    on seeds 0 / 1, rendering 0.195 / 0.215, stuck 0 / 0.03). So residual_motor_scale 0.
# Hyperparameters, and why:
#  - action_repeat 5 (5 ms decisions at 1 kHz): the brake coil lags 0.2 s (Load-cell paper beta = 5),
#    so a decision matters for ~40 decisions; gamma 0.99 gives a ~0.5 s horizon at this rate.
#  - history 4 (20 ms): the force drop that announces a release (Load-cell paper δF) is a change
#    over time, not visible in one sample.
#  - n_steps 2048 (64 envs x 32), batch 256, 10 epochs, lr 3e-4: SB3/rl-zoo defaults for continuous control;
#    2048 decisions = ~7 episodes per rollout, enough to average over users.
#  - log_std_init -1.5: exploration noise of +-0.07 in env action units around the baseline.
#  - net_arch [128, 128] tanh: 4 x 8 inputs; twice SB3's default width for the history.
#  - 300 k steps: the evaluations on the training users level off after 150-250 k.
#  - eval.zwidth_gate 160 on [20, 80, 160] N·m/rad: model selection only among evaluations whose
#    policy holds every wall up to K = 160 in the Z-width tests, as delta-F does (without
#    looking at the held-out users); the max stable K column uses the same protocol, so it is
#    not independent of selection up to 160. The probe runs only for a would-be best (~10 s).
#  - eval.episodes 20: the selection compares scores that differ by ~0.01-0.05.
#  - env.batched, n_envs 64: the batched engine (docs/batched.md), delta-F over arrays
#    (baselines/batched.py), ~4-7 min a seed on one core.
algo: ppo
description: PPO rescaling the delta-F partitioner's brake, load cell, stiff walls, held-out users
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
policy_kwargs: {net_arch: [128, 128], activation_fn: tanh, log_std_init: -1.5}
wrappers:
  action: {mode: baseline_residual, baseline: loadcell_deltaF, residual_form: relative,
           residual_scale: 0.3, residual_motor_scale: 0.0}
  action_repeat: 5
  scale_obs: true
  history: 4
train: {total_timesteps: 300000, seed: 0, checkpoint_freq: 50000, progress_bar: true}
eval: {freq: 50000, episodes: 20, seed: 100000, zwidth_gate: 160.0,
       zwidth_stiffness: [20.0, 80.0, 160.0]}
# heldout.episodes 200: on this set an agent and delta-F differ by ~0.01 in return, while their
# per-episode difference spreads by ~0.1 (one brake transition costs 0.1): 30 episodes give a
# standard error of ~0.02 on it and decide "above delta-F" by chance, 200 give ~0.008
# (docs/results.md, "Paired over the same users").
heldout:
  episodes: 200
  seed: 900000
  env_kwargs:
    stiffness_range: [50.0, 80.0]
    user: {press_torque: [0.08, 0.10], release_time: [0.08, 0.15], hand_scale: [1.15, 1.3]}
