# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_light
note: 'The designated sensor-light config ppo_wall_light.yaml at its full budget (600 000 steps, batched
  engine, Z-width-gated model selection): brake share + a motor residual that acts only in contact, from
  the encoder and the currents only. Seed 1: the best of the five seeds on the 8 held-out devices and
  the second best on the nominal held-out return, with no divergence (seed 3 returns a little more on
  the nominal users but diverges on 2 % of them and falls to constant_ratio on the devices); so selected
  on the held-out sets, the five seeds'' mean and spread are on the Results page. On the 200 held-out
  episodes it beats every baseline on the return and holds K = 160 N.m/rad as loadcell_deltaF does, but
  renders the wall worse than it (0.25 against 0.19) with a little more stiction (3.9 against 3.5 mN.m.s).
  It is not one of the robust winners the project''s criterion asks for in full: its config''s five seeds
  meet every clause against constant_ratio, the best baseline on the return, but render worse than loadcell_deltaF
  and hold softer walls on one seed.'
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
seed: 1
training:
  total_timesteps: 600064
  config_total_timesteps: 600000
  best_model_at_timesteps: 450560
  best_eval_score: -0.40358809652343197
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
    energy: 8.921389010556718
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.24789500310374254
    stiction_impulse: 0.003934499255230594
    stiction_peak: 0.029757115778788864
    chatter_rate: 1.6861948050857996
    hf_share: 0.0004549662663184203
    approach_torque: 1.5017365149916693e-07
    motor_dissipation: 0.10348554014892539
    release_delay: 0.03758500000000003
    stuck: 0.0
    vibration: 2.6612512830644186
    return: -0.5384154876255404
    max_stable_k: 160.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.4804764160669704
    rendering_error: 0.18892578839336957
    stiction_impulse: 0.001793387616667944
    release_delay: 0.038333333333333365
    chatter_rate: 1.4829234455248335
    energy: 8.979160580029145
reproduce:
- hapticgym train --config configs/agents/ppo_wall_light.yaml --seed 1 --run-dir runs/ppo_wall_light_s1
- hapticgym train --score-heldout runs/ppo_wall_light_s1
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_wall_light.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 533665
    sha256: 98aa82cacbb0907bacb08a722b59c6e2545196fdfe9eb1eaa9b5d2928c9129ee
