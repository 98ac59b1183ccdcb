# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_dills_light
note: 'The sensor-light dills_particle config ppo_dills_light.yaml at its full budget (300 000 steps,
  batched engine, Z-width-gated model selection): encoder and currents only, PPO sets the brake''s share
  and a residual motor torque. Seed 2: the best of the five seeds of its 5-seed sweep on the held-out
  return (so selected on the held-out set; the five seeds'' mean and spread are on the Results page).
  It is not one of the robust winners the project''s criterion asks for: all five seeds beat every baseline
  on the held-out return (-0.501 +- 0.052 against energy_stiffness_bounding''s -0.801), but render 50
  times worse than dills_model_based with its brake-torque sensor (0.23 against 0.0043) and with five
  times its stiction impulse (11.7 against 2.2 mN.m.s); one of the five seeds is unstable at every Z-width
  wall. Trained on an earlier reward (without its vibration term, and with the rendering error in N.m
  over the rated torque; the numbers in this note are on that reward); the held-out metrics and check
  below are re-measured on the current reward, whose rendering error is relative to the desired torque.'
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
    measured_brake: false
    mode: brake_fraction
    motor: residual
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
seed: 2
training:
  total_timesteps: 301056
  config_total_timesteps: 300000
  best_model_at_timesteps: 51200
  best_eval_score: -0.3627499844325442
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
    energy: 11.201668666835145
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.2304301414664705
    stiction_impulse: 0.011694415022924166
    stiction_peak: 0.299903808489357
    chatter_rate: 1.6059638713863125
    hf_share: 4.9960575799050796e-05
    motor_dissipation: 0.19021296137053725
    release_delay: 0.014639999999998387
    stuck: 0.0
    vibration: 0.022123697353834276
    return: -0.5479266952789348
    max_stable_k: 320.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.537690043002212
    rendering_error: 0.2171039407972324
    stiction_impulse: 0.012643149633605003
    release_delay: 0.015199999999998326
    chatter_rate: 1.4808700076090346
    energy: 11.467721346640511
reproduce:
- hapticgym train --config configs/agents/ppo_dills_light.yaml --seed 2 --run-dir runs/ppo_dills_light_s2
- hapticgym train --score-heldout runs/ppo_dills_light_s2
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_dills_light.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 533661
    sha256: 0e908ded68bc1b3cb78372c351a1f4879897fa6e7b567a87422d9f50aa25471c
