# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_full
note: 'The designated config ppo_wall_full.yaml at its full budget (300 000 steps, batched engine, Z-width-gated
  model selection): PPO rescaling the loadcell_deltaF partitioner''s brake request. Seed 1: the best of
  the five seeds of its 5-seed sweep on the held-out return (so selected on the held-out set; the five
  seeds'' mean and spread are on the Results page). It is not one of the robust winners the project''s
  criterion asks for: across its five seeds the config equals loadcell_deltaF on the held-out return (-0.7068
  +- 0.0051 against -0.7053; 3 of 5 seeds above, none by two standard errors). It diverged (left the valid
  range) in 8 % of the held-out episodes.'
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
seed: 1
training:
  total_timesteps: 301056
  config_total_timesteps: 300000
  best_model_at_timesteps: 100352
  best_eval_score: -0.4146818510635574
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
    energy: 8.333579542687477
    breakthrough: 0.0
    diverged: 0.08
    rendering_error: 0.1991552903423831
    stiction_impulse: 0.003573937190059412
    stiction_peak: 0.035119568648217143
    chatter_rate: 2.7290833321962435
    hf_share: 0.1490029839132302
    motor_dissipation: 0.27308410197698874
    release_delay: 0.03110000000000002
    stuck: 0.0
    vibration: 23.17755003426979
    return: -0.7001650988986471
    max_stable_k: 160.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.5552065377675298
    rendering_error: 0.18507371045826568
    stiction_impulse: 0.005713203844319572
    release_delay: 0.04333333333333337
    chatter_rate: 1.5513794898864894
    energy: 10.105874384133822
reproduce:
- hapticgym train --config configs/agents/ppo_wall_full.yaml --seed 1 --run-dir runs/ppo_wall_full_s1
- hapticgym train --score-heldout runs/ppo_wall_full_s1
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_wall_full.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 547456
    sha256: 17a6e5ae783847d727ad11532659623a41b76257cafd52777515e10bd57e6e1c
