# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_light
note: 'The designated config ppo_wall_light.yaml at its full budget (600 000 steps, batched engine, Z-width-gated
  model selection), seed 0: the best of the five seeds of its 5-seed sweep on the held-out return (so
  selected on the held-out set; the five seeds'' mean and spread are on the Results page). It is not one
  of the robust winners the config is meant to give: across its five seeds the config does not beat loadcell_deltaF
  reliably.'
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
  total_timesteps: 600064
  config_total_timesteps: 600000
  best_model_at_timesteps: 301056
  best_eval_score: -0.32624970406558995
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
    energy: 9.505070937418422
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.2903950540535562
    stiction_impulse: 0.0036420081561333462
    stiction_peak: 0.036139344100446426
    chatter_rate: 1.7512781494006824
    hf_share: 0.0032766696530433536
    motor_dissipation: 0.749433155724742
    release_delay: 0.04916666666666671
    stuck: 0.0
    vibration: 9.416564194855088
    return: -0.410067687755063
    max_stable_k: 40.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.3885033410170808
    rendering_error: 0.2699815061067176
    stiction_impulse: 0.00379471552644713
    release_delay: 0.050333333333333376
    chatter_rate: 1.5216350103923963
    energy: 9.529786643837356
reproduce:
- hapticgym train --config configs/agents/ppo_wall_light.yaml --seed 0 --run-dir runs/ppo_wall_light_s0
- hapticgym train --score-heldout runs/ppo_wall_light_s0
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_wall_light.yaml --seeds 0-4 --num-cpus
  1)'
files:
  best_model.zip:
    bytes: 533676
    sha256: b08f46f389464faad64342f6122a992c49c2ee292d337a4b171921700065385d
