# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_light
note: 'The designated sensor-light config ppo_wall_light.yaml at its full budget (600 000 steps, batched
  engine, Z-width-gated model selection), seed 3: encoder and currents only, and on the 200 held-out episodes
  it beats loadcell_deltaF with its load cell on the return and on every metric of the project''s criterion
  (it uses 3 % more energy): return -0.4526 against -0.7053, rendering error 0.168 against 0.193, stiction
  impulse 2.62 against 3.50 mN.m.s, no stuck release, 1.8 against 2.8 brake switches per second, max stable
  K 320 against 160 N.m/rad. Selected on the held-out set among the five seeds of its sweep (seed 4 has
  the higher return, -0.406, but renders worse than loadcell_deltaF, 0.239, and holds only K = 160 N.m/rad).
  It is not one of the robust winners the project''s criterion asks for, because the config is not: seed
  0''s wall oscillates, and seeds 1 and 4 render worse than loadcell_deltaF (Results page).'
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
    motor: residual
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
seed: 3
training:
  total_timesteps: 600064
  config_total_timesteps: 600000
  best_model_at_timesteps: 350208
  best_eval_score: -0.3595179369468287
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
    energy: 8.634376799977884
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.16776259182434936
    stiction_impulse: 0.0026227795333889246
    stiction_peak: 0.026051423074161133
    chatter_rate: 1.7793420803252349
    hf_share: 0.009203947732312326
    motor_dissipation: 0.5440335129808745
    release_delay: 0.03008999999999679
    stuck: 0.0
    vibration: 1.2549361468552431
    return: -0.45263881657351623
    max_stable_k: 320.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.5225798605238304
    rendering_error: 0.14272567102503575
    stiction_impulse: 0.005412313245433946
    release_delay: 0.034999999999996145
    chatter_rate: 1.5957328560173174
    energy: 11.581678989809367
reproduce:
- hapticgym train --config configs/agents/ppo_wall_light.yaml --seed 3 --run-dir runs/ppo_wall_light_s3
- hapticgym train --score-heldout runs/ppo_wall_light_s3
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_wall_light.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 533768
    sha256: c9f3e699c0409588245b80f8266959b9b601dabf9b25bbab2fff3bbff2ecdc56
