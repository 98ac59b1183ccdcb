# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_light_short
note: 'A short-budget run of the designated sensor-light config ppo_wall_light.yaml (brake share + a motor
  residual that acts only in contact, encoder and currents): 100 000 of its 600 000 training steps, one
  seed (0), on the current reward. It is not one of the robust 5-seed results; it ships so that the zoo,
  the export and the evaluation commands are wired and tested. Its held-out metrics below are measured,
  not selected.'
config: configs/agents/ppo_wall_light.yaml
algo: ppo
env_id: hapticgym/HybridWall-v0
preset: rossa_loadcell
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
  best_eval_score: -0.5284774011121941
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
    energy: 8.964255334429184
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.45953749105313646
    stiction_impulse: 0.007571580223572172
    stiction_peak: 0.054325868512981955
    chatter_rate: 1.568686755311793
    hf_share: 0.001158358839934023
    approach_torque: 1.5017365149916693e-07
    motor_dissipation: 0.37517032110613435
    release_delay: 0.07696500000000006
    stuck: 0.0
    vibration: 15.26343951309556
    return: -0.8692563520462798
    max_stable_k: 80.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.8219901395829853
    rendering_error: 0.46477547874825936
    stiction_impulse: 0.009500009414950276
    release_delay: 0.07833333333333341
    chatter_rate: 1.303132938460763
    energy: 10.16680135444395
reproduce:
- hapticgym train --config configs/agents/ppo_wall_light.yaml --total-timesteps 100000 --seed 0 --run-dir
  runs/ppo_wall_light_short
- hapticgym train --score-heldout runs/ppo_wall_light_short
files:
  best_model.zip:
    bytes: 533659
    sha256: 8bd6a30164683fa83363eb8be64c76dadf3dfecdcde05bc3f360e7b730a9cf09
