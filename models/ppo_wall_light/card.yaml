# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_light
note: 'The designated sensor-light config ppo_wall_light.yaml at its full budget (600 000 steps, batched
  engine, Z-width-gated model selection), seed 0: encoder and currents only. Seed 0 has the best held-out
  return of the five seeds of its sweep (so selected on the held-out set; the five seeds'' mean and spread
  are on the Results page). On the 200 held-out episodes it beats loadcell_deltaF with its load cell on
  the return, the rendering error, the stiction impulse and the brake switches, and holds half its wall
  (max stable K 80 against 160 N.m/rad). It is not one of the robust winners the project''s criterion
  asks for: the config''s five-seed mean renders worse than loadcell_deltaF and holds softer walls.'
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
seed: 0
training:
  total_timesteps: 600064
  config_total_timesteps: 600000
  best_model_at_timesteps: 301056
  best_eval_score: -0.38261963151604006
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
    energy: 8.82374110978505
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.1873381768085779
    stiction_impulse: 0.0032376498190316875
    stiction_peak: 0.028905791350791486
    chatter_rate: 1.7695648208478054
    hf_share: 0.004701388681668053
    motor_dissipation: 0.14351331923594887
    release_delay: 0.035394999999999587
    stuck: 0.0
    vibration: 5.68502857477793
    return: -0.5173058289273785
    max_stable_k: 80.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.49879876144472907
    rendering_error: 0.14137662621365346
    stiction_impulse: 0.004291004705758747
    release_delay: 0.04400000000000004
    chatter_rate: 1.543131558775155
    energy: 10.800579136203693
reproduce:
- hapticgym train --config configs/agents/ppo_wall_light.yaml --seed 0 --run-dir runs/ppo_wall_light_s0
- hapticgym train --score-heldout runs/ppo_wall_light_s0
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_wall_light.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 533708
    sha256: fa5515d9ede183bf11ccb21aeacecdf08a3f2205ae4fbc87afe90da7d7fb2563
