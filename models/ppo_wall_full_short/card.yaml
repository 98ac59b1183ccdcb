# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_wall_full_short
note: 'A short-budget run of ppo_wall_full.yaml (the designated full-sensor design, brake fraction +
  residual motor): 100 000 of its 600 000 training steps, one seed (0). It is not one of the robust 5-seed winners; it
  ships so that the zoo, the export and the evaluation commands are wired and tested. Its held-out metrics
  below are measured, not selected. Trained on an earlier reward (without its vibration term, and with
  the rendering error in N.m over the rated torque; the numbers in this note are on that reward); the
  held-out metrics and check below are re-measured on the current reward, whose rendering error is relative
  to the desired torque. It diverged (left the valid range) in 3 % of the held-out episodes.'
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
seed: 0
training:
  total_timesteps: 100352
  config_total_timesteps: 600000
  best_model_at_timesteps: 100352
  best_eval_score: -0.3399599885861112
  cpu_seconds: 78.89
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
    energy: 9.553588616266333
    breakthrough: 0.0
    diverged: 0.03333333333333333
    rendering_error: 0.2578925449211869
    stiction_impulse: 0.00259621426252501
    stiction_peak: 0.017630812551938158
    chatter_rate: 1.9745012242548
    hf_share: 0.0711058457713717
    motor_dissipation: 0.40950463931660686
    release_delay: 0.024733333333333017
    stuck: 0.0
    vibration: 23.168047349809108
    return: -0.7552231726821405
    max_stable_k: 80.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.6191722488476964
    rendering_error: 0.1434518738897962
    stiction_impulse: 0.0036721191660550588
    release_delay: 0.021666666666666685
    chatter_rate: 2.176267985946268
    energy: 10.54874940220625
reproduce:
- hapticgym train --config configs/agents/ppo_wall_full.yaml --total-timesteps 100000 --seed
  0 --run-dir runs/ppo_wall_full_short
- hapticgym train --score-heldout runs/ppo_wall_full_short
files:
  best_model.zip:
    bytes: 536660
    sha256: a7fb69721af6b020aaf525f0a63fa936251f60e69552d792542ce959c77fa542
