# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_full
note: 'The designated config ppo_wall_full.yaml at its full budget (600 000 steps, batched engine, Z-width-gated
  model selection), seed 2: the best of the five seeds of its 5-seed sweep on the held-out return (so
  selected on the held-out set; the five seeds'' mean and spread are on the Results page). It is not one
  of the robust winners the config is meant to give: across its five seeds the config does not beat loadcell_deltaF
  reliably.'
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
seed: 2
training:
  total_timesteps: 600064
  config_total_timesteps: 600000
  best_model_at_timesteps: 301056
  best_eval_score: -0.3412274159416604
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
    energy: 9.484801273667701
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.2487357899776081
    stiction_impulse: 0.004546533790168105
    stiction_peak: 0.03292188988551739
    chatter_rate: 1.8889129645280798
    hf_share: 0.004506477276192698
    motor_dissipation: 0.7546662224281956
    release_delay: 0.04256666666666671
    stuck: 0.0
    vibration: 7.838232447304092
    return: -0.40677222452183176
    max_stable_k: 80.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.391889832510316
    rendering_error: 0.2183415219786102
    stiction_impulse: 0.0060701058129674955
    release_delay: 0.05600000000000005
    chatter_rate: 1.4173407388939676
    energy: 10.865108153038818
reproduce:
- hapticgym train --config configs/agents/ppo_wall_full.yaml --seed 2 --run-dir runs/ppo_wall_full_s2
- hapticgym train --score-heldout runs/ppo_wall_full_s2
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_wall_full.yaml --seeds 0-4 --num-cpus
  1)'
files:
  best_model.zip:
    bytes: 547504
    sha256: 6d2c0033bb42d620ba1aa421eb249f7f9ad0e0389011bd22ae275be8ddd41aef
