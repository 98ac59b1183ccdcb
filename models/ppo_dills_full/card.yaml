# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_dills_full
note: 'The designated dills_particle config ppo_dills_full.yaml at its full budget (300 000 steps, batched
  engine, Z-width-gated model selection): PPO sets the brake''s share of the desired torque, the motor
  renders what the measured brake torque leaves missing. Seed 4: the best of the five seeds of its 5-seed
  sweep on the held-out return (so selected on the held-out set; the five seeds'' mean and spread are
  on the Results page). It is not one of the robust winners the project''s criterion asks for: all five
  seeds beat every baseline on the held-out return (-0.529 +- 0.044 against energy_stiffness_bounding''s
  -0.801 and dills_model_based''s -0.886) and render as well as dills_model_based, but with six times
  its stiction impulse (12.6 against 2.2 mN.m.s): the wall is sticky when the user pulls out.'
config: configs/agents/ppo_dills_full.yaml
algo: ppo
env_id: hapticgym/HybridWall-v0
preset: dills_particle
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
    measured_brake: true
    mode: brake_fraction
    motor: complement
    residual_form: absolute
    residual_motor_scale: null
    residual_scale: 0.2
  action_repeat: 25
  curriculum:
    start_fraction: 0.3
    steps: 0
  history: 4
  scale_obs: true
  vibration_penalty: 0.0
seed: 4
training:
  total_timesteps: 301056
  config_total_timesteps: 300000
  best_model_at_timesteps: 301056
  best_eval_score: -0.362452898849692
  cpu_seconds: null
heldout:
  env_kwargs:
    stiffness_range:
    - 158.0
    - 320.0
    user:
      press_torque:
      - 0.76
      - 0.95
      release_time:
      - 0.08
      - 0.15
      hand_scale:
      - 1.15
      - 1.3
  episodes: 30
  seed: 900000
  metrics:
    energy: 10.85306417423312
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.0043759372589142085
    stiction_impulse: 0.01260826369238544
    stiction_peak: 0.2680749649699078
    chatter_rate: 3.486797290726143
    hf_share: 0.00036612272904086335
    motor_dissipation: 0.0679046082225472
    release_delay: 0.0084733333333324
    stuck: 0.0
    vibration: 0.058984662862107774
    return: -0.44813152405242473
    max_stable_k: 320.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.423578264661663
    rendering_error: 0.004012601324625292
    stiction_impulse: 0.014598504236532533
    release_delay: 0.008599999999999053
    chatter_rate: 2.9076530676071783
    energy: 10.867942410076212
reproduce:
- hapticgym train --config configs/agents/ppo_dills_full.yaml --seed 4 --run-dir runs/ppo_dills_full_s4
- hapticgym train --score-heldout runs/ppo_dills_full_s4
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_dills_full.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 547455
    sha256: 623905c073e5db94f2017b0ababb9f4737a56da546dd1d06b4256521a44d55f5
