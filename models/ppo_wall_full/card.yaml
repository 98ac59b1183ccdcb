# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_full
note: 'The designated config ppo_wall_full.yaml at its full budget (300 000 steps, batched engine, Z-width-gated
  model selection): PPO rescaling the loadcell_deltaF partitioner''s brake request. Seed 3: the best of
  the five seeds of its 5-seed sweep on the held-out return (so selected on the held-out set; the five
  seeds'' mean and spread are on the Results page). It is not one of the robust winners the config is
  meant to give: across its five seeds the config matches loadcell_deltaF (return -0.447 +- 0.009 against
  -0.446) but does not beat it reliably (2 of 5 seeds above). It diverged (left the valid range) in 7
  % of the held-out episodes.'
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
    mode: baseline_residual
    motor: complement
    residual_form: relative
    residual_motor_scale: 0.0
    residual_scale: 0.3
  action_repeat: 5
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
  best_model_at_timesteps: 251904
  best_eval_score: -0.3623977483288514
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
    energy: 8.759710892107714
    breakthrough: 0.0
    diverged: 0.06666666666666667
    rendering_error: 0.1950784266803958
    stiction_impulse: 0.0035727771272610963
    stiction_peak: 0.03445002436781198
    chatter_rate: 2.1151493456723207
    hf_share: 0.19425441756251888
    motor_dissipation: 0.27573723086374125
    release_delay: 0.027966666666666692
    stuck: 0.0
    vibration: 24.029230265363008
    return: -0.4384658352997316
    max_stable_k: 160.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.46516313041580837
    rendering_error: 0.19051172929100255
    stiction_impulse: 0.005340517818679645
    release_delay: 0.02666666666666669
    chatter_rate: 2.1889442723732224
    energy: 8.603365108521357
reproduce:
- hapticgym train --config configs/agents/ppo_wall_full.yaml --seed 3 --run-dir runs/ppo_wall_full_s3
- hapticgym train --score-heldout runs/ppo_wall_full_s3
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_wall_full.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 547461
    sha256: 94583071c76fa6f6c4fe32e438de793eb04f3b695cbca0cb7e252ac64163969f
