# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_dills_full
note: 'The designated dills_particle config ppo_dills_full.yaml at its full budget (300 000 steps, batched
  engine, Z-width-gated model selection): PPO sets the brake''s share of the desired torque, the motor
  renders what the measured brake torque leaves missing, and the brake request is zero on every tick the
  measured brake torque cannot render the desired torque (Dills et al.''s passive partitioning). Seed
  3: the best of the five seeds of its sweep on the held-out return (so selected on the held-out set;
  the five seeds'' mean and spread are on the Results page). It is not one of the robust winners the project''s
  criterion asks for: the config''s five seeds only equal motor_only and energy_stiffness_bounding on
  the held-out return (-0.491 +- 0.010 against -0.498 and -0.501, none above by two standard errors, scored
  before the reward''s approach floor, which charges the brake''s drag on the way to the wall); it renders
  as well as dills_model_based (0.0041 against 0.0043) and switches its brake half as often, but eight
  times as often as energy_stiffness_bounding, and sticks 1.3 times its impulse.'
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
    brake_gate: feasible
    measured_brake: true
    mode: brake_fraction
    motor: complement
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
  best_model_at_timesteps: 301056
  best_eval_score: -0.33201082775759777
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
    energy: 10.278653767335022
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.00409880685697837
    stiction_impulse: 0.0023564743455479716
    stiction_peak: 0.07556481171208874
    chatter_rate: 4.363704310477175
    hf_share: 0.0003672667758561695
    approach_torque: 0.0015211314672158645
    motor_dissipation: 0.07049772952476048
    release_delay: 0.008793333333332366
    stuck: 0.0
    vibration: 0.06374593948178682
    return: -0.4774298544634204
    max_stable_k: 320.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.3999108389644877
    rendering_error: 0.0037065930215568533
    stiction_impulse: 0.0025137098602006813
    release_delay: 0.00879999999999903
    chatter_rate: 2.9072424768549365
    energy: 10.094239892312876
reproduce:
- hapticgym train --config configs/agents/ppo_dills_full.yaml --seed 3 --run-dir runs/ppo_dills_full_s3
- hapticgym train --score-heldout runs/ppo_dills_full_s3
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_dills_full.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 547455
    sha256: 1c0b7a9709e5ab0d9f44bd323537aa7da2b5afa2702bbf859aa12a1c00cbb05f
