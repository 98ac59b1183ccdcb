# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_full
note: 'The designated config ppo_wall_full.yaml at its full budget (600 000 steps, batched engine, Z-width-gated
  model selection): PPO choosing the brake''s share of the desired torque and a residual motor torque,
  with the drum load cell in its observation. Seed 2: the best of the five seeds of its sweep on the held-out
  return (so selected on the held-out set; the five seeds'' mean and spread are on the Results page),
  and the one of them that holds K = 160 N.m/rad as loadcell_deltaF does. On the 200 held-out episodes
  it beats every baseline on the return and switches the brake a third less often than loadcell_deltaF,
  but renders the wall worse than it (rendering error 0.27 against 0.19) with a longer release. It is
  not one of the robust winners the project''s criterion asks for: its config meets the criterion''s seed
  count, not its rendering and wall-stiffness clauses.'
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
seed: 2
training:
  total_timesteps: 600064
  config_total_timesteps: 600000
  best_model_at_timesteps: 100352
  best_eval_score: -0.4402703984804603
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
    energy: 9.245401325689919
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.27302869078348374
    stiction_impulse: 0.004347901185319545
    stiction_peak: 0.03695340889720103
    chatter_rate: 1.7882059933960672
    hf_share: 0.0014147040511552306
    motor_dissipation: 0.14452900600528193
    release_delay: 0.044774999999998115
    stuck: 0.0
    vibration: 3.31833377260161
    return: -0.48726840708100283
    max_stable_k: 160.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.44312054851187915
    rendering_error: 0.18212630969713603
    stiction_impulse: 0.0026022803395901266
    release_delay: 0.045333333333329895
    chatter_rate: 1.5468944470018584
    energy: 9.362064812010976
reproduce:
- hapticgym train --config configs/agents/ppo_wall_full.yaml --seed 2 --run-dir runs/ppo_wall_full_s2
- hapticgym train --score-heldout runs/ppo_wall_full_s2
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_wall_full.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 547523
    sha256: 5894b2a5046d7dfa4fa68448fe2c6cdead5d6353d7bbec4665c8ca30a0ec9414
