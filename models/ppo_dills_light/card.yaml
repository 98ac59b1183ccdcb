# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_dills_light
note: 'The sensor-light dills_particle config ppo_dills_light.yaml at its full budget (300 000 steps,
  batched engine, Z-width-gated model selection): encoder and currents only, PPO sets the brake''s share
  and a residual motor torque. Seed 0: the best of the five seeds of its sweep on the held-out return
  (so selected on the held-out set; the five seeds'' mean and spread are on the Results page). It is not
  one of the robust winners the project''s criterion asks for: on the held-out return every seed of the
  config is below motor_only and energy_stiffness_bounding (this one -0.58 against -0.50); it holds the
  brake into the pull-out, with a stiction impulse seven times theirs (12.5 against 1.7-1.8 mN.m.s), and
  renders sixty times worse than dills_model_based with its brake-torque sensor (0.26 against 0.0043).'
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
    motor: residual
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
seed: 0
training:
  total_timesteps: 301056
  config_total_timesteps: 300000
  best_model_at_timesteps: 51200
  best_eval_score: -0.5300330968206157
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
    energy: 11.799298593358522
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.26167210862809637
    stiction_impulse: 0.012506894147908683
    stiction_peak: 0.2977375102702642
    chatter_rate: 1.6081972049694715
    hf_share: 9.59964392782518e-05
    motor_dissipation: 0.32207611635705624
    release_delay: 0.015086666666665005
    stuck: 0.0
    vibration: 0.031155577285528136
    return: -0.5823252252406143
    max_stable_k: 320.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.5651272442550755
    rendering_error: 0.2457406684570483
    stiction_impulse: 0.013271707342448182
    release_delay: 0.015599999999998282
    chatter_rate: 1.4799949693036594
    energy: 11.957845266600065
reproduce:
- hapticgym train --config configs/agents/ppo_dills_light.yaml --seed 0 --run-dir runs/ppo_dills_light_s0
- hapticgym train --score-heldout runs/ppo_dills_light_s0
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_dills_light.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 533653
    sha256: 0dffe2ae64769363ed48d4d2d8fc0b39aa7bd651f97a9d599a3d6e4394e817f7
