# Residual RL on the best published partitioner of the full task: the env action is the
# load-cell delta-F partitioner's (Load-cell paper eq. 3-8, baselines/loadcell_deltaF.py, with its own
# delta-F window state) plus 0.3 x the agent's action (brake ±15 % of rated torque, motor ±30 %
# of peak torque). A zero action IS the baseline, so the agent starts where the baseline is and
# only learns corrections. Training objective: the env reward + the vibration penalty of
# ppo_wall_smooth.yaml (0.01). Same env, training distribution and held-out set as
# ppo_wall_full.yaml; 400k decisions (the delta-F baseline costs per-tick Python time).
# Measured (the same additive form at residual_scale 0.3 and log_std_init -1.5 on the batched
# engine, seed 0, 300 k steps): on the held-out users it holds a little brake where delta-F
# released it (stuck share 0.70, return -0.496 against delta-F's -0.446). ppo_wall_full_deltaF.yaml
# therefore rescales delta-F's brake request instead (residual_form relative), which cannot.
#  - log_std_init -1.5: exploration noise of ±0.07 in env action units around the baseline.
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
description: PPO residual on loadcell_deltaF, brake fraction + residual motor, stiff walls, held-out users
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
policy_kwargs: {net_arch: [128, 128], activation_fn: tanh, log_std_init: -1.5}
wrappers:
  action: {mode: baseline_residual, baseline: loadcell_deltaF, residual_scale: 0.3}
  vibration_penalty: 0.01
  action_repeat: 5
  scale_obs: true
  history: 4
train: {total_timesteps: 400000, seed: 0, checkpoint_freq: 50000, progress_bar: true}
eval: {freq: 50000, episodes: 10, seed: 100000}
heldout:
  episodes: 30
  seed: 900000
  env_kwargs:
    stiffness_range: [50.0, 80.0]
    user: {press_torque: [0.08, 0.10], release_time: [0.08, 0.15], hand_scale: [1.15, 1.3]}
