# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs
# pickled code: load only zoo files or your own runs.
name: sac_wall_full
note: 'SAC on the designated full task, sac_wall_full.yaml at its full budget (600 000 steps, batched
  engine, Z-width-gated model selection): the brake''s share of the desired torque and a residual motor
  torque that acts only in contact, with the drum load cell in its observation. Seed 4: the best of the
  five seeds of its sweep on the held-out return and on the 8 held-out devices (so selected on the held-out
  sets; the five seeds'' mean and spread are on the Results page). On the 200 held-out episodes it has
  the best return of every agent and baseline there, a fifth of loadcell_deltaF''s stiction impulse, fewer
  brake switches than constant_ratio and holds K = 160 N.m/rad, but renders the wall worse than loadcell_deltaF
  (0.25 against 0.19). It is not one of the robust winners the project''s criterion asks for in full:
  its config''s five seeds meet every clause against constant_ratio and every clause but the rendering
  error against loadcell_deltaF.'
config: configs/agents/sac_wall_full.yaml
algo: sac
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
  total_timesteps: 600000
  config_total_timesteps: 600000
  best_model_at_timesteps: 600000
  best_eval_score: -0.42131673235175116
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
    energy: 5.481995844404719
    breakthrough: 0.0
    diverged: 0.0
    rendering_error: 0.2512119984566543
    stiction_impulse: 0.0007402658280223597
    stiction_peak: 0.0420844555231002
    chatter_rate: 1.6573249991196557
    hf_share: 0.004010587426112676
    approach_torque: 1.5017365149916693e-07
    motor_dissipation: 0.1583491984264339
    release_delay: 0.04178500000000003
    stuck: 0.0
    vibration: 2.6198236254559073
    return: -0.4146755276534688
    max_stable_k: 160.0
check:
  episodes: 3
  seed: 900000
  metrics:
    return: -0.41308518609294315
    rendering_error: 0.2187866252964845
    stiction_impulse: 0.000701073437513674
    release_delay: 0.050000000000000044
    chatter_rate: 1.5050687743205098
    energy: 6.003092498586923
reproduce:
- hapticgym train --config configs/agents/sac_wall_full.yaml --seed 4 --run-dir runs/sac_wall_full_s4
- hapticgym train --score-heldout runs/sac_wall_full_s4
- '(or all five seeds: hapticgym sweep --config configs/agents/sac_wall_full.yaml --seeds 0-4 --num-cpus
  2)'
files:
  best_model.zip:
    bytes: 985360
    sha256: c5cc477d86d3921c3fba362df6d202c7bf1bfc1170f6b30579056d3898485d18
