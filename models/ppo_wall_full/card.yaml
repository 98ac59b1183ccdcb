# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_full
note: 'The designated config ppo_wall_full.yaml at its full budget (300 000 steps, batched engine, Z-width-gated
  model selection): PPO rescaling the loadcell_deltaF partitioner''s brake request. Seed 0: the best of
  the five seeds of its sweep on the held-out return (so selected on the held-out set; the five seeds''
  mean and spread are on the Results page). It is not one of the robust winners the project''s criterion
  asks for: across its five seeds the config is a little above loadcell_deltaF on the held-out return
  (4 of 5 seeds) and no seed reaches constant_ratio''s return, the best baseline''s on this reward. It
  diverged (left the valid range) in 6 % of the held-out episodes.'
config: configs/agents/ppo_wall_full.yaml
algo: ppo
env_id: hapticgym/HybridWall-v0
preset: rossa_loadcell
sensors: device
obs_fields:
- theta
- omega
- tau_d
- brake_torque
- brake_current
- motor_current
- last_brake
- last_motor
wrappers:
  action:
    baseline: loadcell_deltaF
    brake_gate: none
    measured_brake: false
    mode: baseline_residual
    motor: complement
    release_distance: 0.001
    residual_brake_max: null
    residual_form: relative
    residual_motor_scale: 0.0
    residual_scale: 0.3
  action_repeat: 5
  curriculum:
    start_fraction: 0.3
    steps: 0
  history: 4
  scale_obs: true
  vibration_penalty: 0.0
seed: 0
training:
  total_timesteps: 301056
  config_total_timesteps: 300000
  best_model_at_timesteps: 251904
  best_eval_score: -0.5204453432088443
  cpu_seconds: null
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
  metrics:
    energy: 8.338215205175501
    breakthrough: 0.0
    diverged: 0.06
    rendering_error: 0.19356456873736236
    stiction_impulse: 0.0033970235697130574
    stiction_peak: 0.03370563563116628
    chatter_rate: 2.659875697513138
    hf_share: 0.1521923475055378
    motor_dissipation: 0.27054259698195965
    release_delay: 0.030060000000000024
    stuck: 0.0
    vibration: 22.595989174293027
    return: -0.7505588926323931
    max_stable_k: 160.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.6154424717638952
    rendering_error: 0.19460978718954436
    stiction_impulse: 0.005585746218783658
    release_delay: 0.04700000000000004
    chatter_rate: 1.5046985370469048
    energy: 8.288445460918291
reproduce:
- hapticgym train --config configs/agents/ppo_wall_full.yaml --seed 0 --run-dir runs/ppo_wall_full_s0
- hapticgym train --score-heldout runs/ppo_wall_full_s0
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_wall_full.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 547461
    sha256: 40417d75f400ab8093f08bbe208c1618bca0e57616240229b88c5c185962c301
