# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_dills_light
note: 'The sensor-light dills_particle config ppo_dills_light.yaml at its full budget (300 000 steps,
  batched engine, Z-width-gated model selection): brake share + a motor residual that acts only in contact,
  from the encoder and the currents only. Seed 3: the best of the five seeds of its sweep on the held-out
  return (so selected on the held-out set; the five seeds'' mean and spread are on the Results page),
  and the only one above motor_only (by +0.006, well inside one standard error). It renders the wall better
  than motor_only and energy_stiffness_bounding (0.16 against 0.30 and 0.27) but, without a brake-torque
  sensor, releases the brake late: six times their stiction impulse. It is not one of the robust winners
  the project''s criterion asks for. It diverged (left the valid range) in 3 % of the held-out episodes.'
config: configs/agents/ppo_dills_light.yaml
algo: ppo
env_id: hapticgym/HybridWall-v0
preset: dills_particle
sensors: light
obs_fields:
- theta
- omega
- tau_d
- brake_current
- motor_current
- last_brake
- last_motor
wrappers:
  action:
    baseline: loadcell_deltaF
    brake_gate: none
    measured_brake: false
    mode: brake_fraction
    motor: contact_residual
    release_distance: 0.001
    residual_brake_max: null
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
seed: 3
training:
  total_timesteps: 301056
  config_total_timesteps: 300000
  best_model_at_timesteps: 151552
  best_eval_score: -0.39363953475816443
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
    energy: 13.143965462320342
    breakthrough: 0.0
    diverged: 0.03333333333333333
    rendering_error: 0.1597303439410459
    stiction_impulse: 0.010534389876716361
    stiction_peak: 0.2476191924494587
    chatter_rate: 1.5482076471618076
    hf_share: 0.00028141754955616236
    approach_torque: 0.018386824520835454
    motor_dissipation: 0.08776895908720886
    release_delay: 0.014026666666665123
    stuck: 0.0
    vibration: 0.021323837365243084
    return: -0.497477951914978
    max_stable_k: 320.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.5081694446815767
    rendering_error: 0.15319134756920258
    stiction_impulse: 0.01156597908403016
    release_delay: 0.014999999999998348
    chatter_rate: 1.4368465266963
    energy: 13.695981977161367
reproduce:
- hapticgym train --config configs/agents/ppo_dills_light.yaml --seed 3 --run-dir runs/ppo_dills_light_s3
- hapticgym train --score-heldout runs/ppo_dills_light_s3
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_dills_light.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 533669
    sha256: 96777623b977807683c95eb0bdc818b6f1b6bb4a74695f1475f29956cf1dc2e0
