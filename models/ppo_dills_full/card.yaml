# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: ppo_dills_full
note: 'The designated dills_particle config ppo_dills_full.yaml at its full budget (300 000 steps, batched
  engine, Z-width-gated model selection): PPO sets the brake''s share of the desired torque, the motor
  renders what the measured brake torque leaves missing, and the brake request is zero on every tick the
  measured brake torque cannot render the desired torque (Dills et al.''s passive partitioning). Seed
  3: the best of the five seeds of its 5-seed sweep on the held-out return (so selected on the held-out
  set; seeds 0 and 4 are within 3e-5 of it; the five seeds'' mean and spread are on the Results page).
  It is not one of the robust winners the project''s criterion asks for: all five seeds beat every baseline
  on the held-out return (-0.492 +- 0.031 against energy_stiffness_bounding''s -0.801 and dills_model_based''s
  -0.886) and render as well as dills_model_based, but stick 1.3 times energy_stiffness_bounding''s impulse
  (2.35 against 1.78 mN.m.s) and switch the brake 8 times as often (4.6 against 0.55 per s). Trained on
  an earlier reward (without its vibration term, and with the rendering error in N.m over the rated torque;
  the numbers in this note are on that reward); the held-out metrics and check below are re-measured on
  the current reward, whose rendering error is relative to the desired torque.'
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
  best_model_at_timesteps: 251904
  best_eval_score: -0.3401654805258655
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
    energy: 10.284528533013434
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.004096586601140176
    stiction_impulse: 0.0023702809474884655
    stiction_peak: 0.07644085546159572
    chatter_rate: 4.37799075013678
    hf_share: 0.00037019971092033403
    motor_dissipation: 0.0706332176314323
    release_delay: 0.008806666666665696
    stuck: 0.0
    vibration: 0.0640315507107989
    return: -0.47752252259953354
    max_stable_k: 320.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.4001319716319956
    rendering_error: 0.0036942610753599725
    stiction_impulse: 0.0025319344174678884
    release_delay: 0.00886666666666569
    chatter_rate: 2.906860352421923
    energy: 10.107421578450628
reproduce:
- hapticgym train --config configs/agents/ppo_dills_full.yaml --seed 3 --run-dir runs/ppo_dills_full_s3
- hapticgym train --score-heldout runs/ppo_dills_full_s3
- '(or all five seeds: hapticgym sweep --config configs/agents/ppo_dills_full.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 547456
    sha256: e7db16eb6d212aecdae9563cdb16e371f1e4a25ce6437b18dd6f8713fe688a1c
