# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_light_short
note: 'A short-budget run of the designated config ppo_wall_light.yaml: 100 000 of its 600 000 training
  steps, one seed (0). It is not one of the robust 5-seed winners; it ships so that the zoo, the export
  and the evaluation commands are wired and tested. Its held-out metrics below are measured, not selected.
  Trained on an earlier reward (without its vibration term, and with the rendering error in N.m over the
  rated torque; the numbers in this note are on that reward); the held-out metrics and check below are
  re-measured on the current reward, whose rendering error is relative to the desired torque. It diverged
  (left the valid range) in 70 % of the held-out episodes.'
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
    measured_brake: false
    mode: brake_fraction
    motor: residual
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
  best_eval_score: -0.3830289667198475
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
  episodes: 30
  seed: 900000
  metrics:
    energy: 11.851882535737722
    breakthrough: 0.0
    diverged: 0.7
    rendering_error: 0.31960478692918726
    stiction_impulse: 0.0013467867174275549
    stiction_peak: 0.007967579008662535
    chatter_rate: 3.741315561077373
    hf_share: 0.7194182515715268
    motor_dissipation: 0.7579673046200028
    release_delay: 0.001466666666666668
    stuck: 0.0
    vibration: 108.78220498640844
    return: -1.7806407869636385
    max_stable_k: 40.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -1.6811830027841361
    rendering_error: 0.2724741841306812
    stiction_impulse: 0.0012892420870862838
    release_delay: 0.0010000000000000009
    chatter_rate: 2.7235618013427882
    energy: 12.343460622095398
reproduce:
- hapticgym train --config configs/agents/ppo_wall_light.yaml --total-timesteps 100000 --seed 0 --run-dir
  runs/ppo_wall_light_short
- hapticgym train --score-heldout runs/ppo_wall_light_short
files:
  best_model.zip:
    bytes: 524159
    sha256: 20c9b76651f80527a8640b49a6d6ea2996ceaf25de05003f633a456e2407617e
