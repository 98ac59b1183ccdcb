# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_full
note: 'The designated config ppo_wall_full.yaml at its full budget (600 000 steps, batched engine, Z-width-gated
  model selection): PPO choosing the brake''s share of the desired torque and a residual motor torque
  that acts only in contact, with the drum load cell in its observation. Seed 4: the best of the five
  seeds of its sweep on the held-out return and on the 8 held-out devices (so selected on the held-out
  sets; the five seeds'' mean and spread are on the Results page), and the one of them that holds K =
  160 N.m/rad as loadcell_deltaF does. On the 200 held-out episodes it beats every baseline on the return,
  sticks about as little as loadcell_deltaF and switches the brake a third less often, but renders the
  wall worse than it (rendering error 0.23 against 0.19). It is not one of the robust winners the project''s
  criterion asks for: its config''s five seeds render worse than loadcell_deltaF, hold softer walls and
  switch the brake a little more often than constant_ratio.'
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
seed: 4
training:
  total_timesteps: 600064
  config_total_timesteps: 600000
  best_model_at_timesteps: 200704
  best_eval_score: -0.4014577509408862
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
    energy: 9.003897585858363
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.2286786052105365
    stiction_impulse: 0.00382767033302003
    stiction_peak: 0.031957919770344546
    chatter_rate: 1.7639250699320943
    hf_share: 0.000871291313943876
    approach_torque: 1.5017365149916693e-07
    motor_dissipation: 0.18045180272826764
    release_delay: 0.04077500000000003
    stuck: 0.0
    vibration: 7.174342644513837
    return: -0.557481732612123
    max_stable_k: 160.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.4969921152869589
    rendering_error: 0.16805278901197798
    stiction_impulse: 0.002432336559561869
    release_delay: 0.039666666666666704
    chatter_rate: 1.5156127297277446
    energy: 9.572878476963012
reproduce:
- hapticgym train --config configs/agents/ppo_wall_full.yaml --seed 4 --run-dir runs/ppo_wall_full_s4
- hapticgym train --score-heldout runs/ppo_wall_full_s4
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_wall_full.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 547455
    sha256: c3977c2160cb9a432c85bb07cec77b6b4c5fa0e83c9dcb94fac571d676a4922f
