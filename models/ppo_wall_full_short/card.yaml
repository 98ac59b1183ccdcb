# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_full_short
note: 'A short-budget run of the designated full-sensor config ppo_wall_full.yaml (brake share + a motor
  residual that acts only in contact, load cell): 100 000 of its 600 000 training steps, one seed (0),
  on the current reward. It is not one of the robust 5-seed results; it ships so that the zoo, the export
  and the evaluation commands are wired and tested. Its held-out metrics below are measured, not selected.'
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
    mode: brake_fraction
    motor: contact_residual
    release_distance: 0.001
    residual_brake_max: null
    residual_form: absolute
    residual_motor_scale: null
    residual_scale: 0.2
  action_repeat: 5
  curriculum:
    start_fraction: 0.3
    steps: 0
  history: 4
  scale_obs: true
  vibration_penalty: 0.0
seed: 0
training:
  total_timesteps: 100352
  config_total_timesteps: 600000
  best_model_at_timesteps: 100352
  best_eval_score: -0.4576249513552163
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
    energy: 9.460786089147364
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.27392253620701035
    stiction_impulse: 0.004228204428694257
    stiction_peak: 0.03222295548106353
    chatter_rate: 1.89981752956653
    hf_share: 0.0026709584991972376
    approach_torque: 1.5017365149916693e-07
    motor_dissipation: 0.2691675281286346
    release_delay: 0.039875000000000035
    stuck: 0.0
    vibration: 17.007540632752015
    return: -0.6792134493291664
    max_stable_k: 80.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.625280543277693
    rendering_error: 0.23089099061105411
    stiction_impulse: 0.003929947383307299
    release_delay: 0.04766666666666671
    chatter_rate: 1.5982545718059902
    energy: 9.88178546427119
reproduce:
- hapticgym train --config configs/agents/ppo_wall_full.yaml --total-timesteps 100000 --seed 0 --run-dir
  runs/ppo_wall_full_short
- hapticgym train --score-heldout runs/ppo_wall_full_short
files:
  best_model.zip:
    bytes: 547448
    sha256: ae5774a0670d739735d13a925b3a42d59fd816d57a739b9effd38fcd967d71fb
