# Hybrid actuator with a 1-DOF load cell on the brake drum (Load-cell paper).
# Every number cites its paper by key (docs/references.md: §, eq., figure) or is marked ASSUMPTION with its reason.
name: rossa_loadcell
description: >-
  Particle brake (110 mN·m) and DC motor (34 mN·m/A, 150 mN·m peak) on one shaft, 2048-ppr
  encoder, FUTEK load cell on the brake drum (140 Hz), 1 kHz controller (Load-cell paper §III).
control_rate: 1000.0        # Load-cell paper §III: Simulink Desktop Real Time at 1 kHz
substeps: 2                 # ASSUMPTION: 2 kHz physics; hand/grip modes < 100 Hz, Karnopp is implicit
computational_delay: false  # ASSUMPTION: Load-cell paper does not report one
moment_arm: 0.03            # ASSUMPTION: handle "at the centre of the shaft" (§III), 30 mm grip radius
mechanics:
  inertia: 4.0e-5           # ASSUMPTION: motor + brake rotors + couplers + handle (not reported)
  viscous_damping: 2.0e-4   # ASSUMPTION: bearings and couplers (not reported)
  max_angle: 6.0            # valid range of the simulation (blow-up detection)
  max_speed: 200.0          # valid range of the simulation (blow-up detection)
  effects: [viscous_damping]
brake:
  rated_torque: 0.110       # Load-cell paper §III: 24 V Placid particle brake, 110 mN·m
  rated_current: 0.29       # ASSUMPTION: 24 V coil of ~7 W (Placid B-series class)
  qs_poly: [1.0, 0.0, 0.0]  # Load-cell paper §III: "brake torque controlled proportional to the applied voltage"
  magnetic_hysteresis_width: 0.0   # Load-cell paper §III: "magnetic hysteresis ... neglected"
  coil_model: first_order   # Load-cell paper §III: H-bridge voltage drive
  coil_time_constant: 0.2   # Load-cell paper §III: beta = 5 (eq. 5: h(t) = exp(-beta t)), 1/beta = 0.2 s
  coil_resistance: 83.0     # ASSUMPTION: 24 V / 0.29 A
  drag_torque: 0.0          # Load-cell paper §III: "off-state torque ... neglected"
  dahl_stiffness: 20.0      # not used (Karnopp model, Load-cell paper eq. 1); kept for effect switching
  effects: [electrical_lag, torque_saturation]
motor:
  torque_constant: 0.034    # Load-cell paper §III: 34 mN·m/A (experimentally determined)
  back_emf_constant: 0.034  # SI: Ce = Cm for an ideal DC motor
  resistance: 2.5           # ASSUMPTION: 24 V DC motor of this size
  inductance: 2.0e-4        # ASSUMPTION
  ratio: 1.0                # Load-cell paper §III: motor and brake shafts coupled directly
  max_current: 4.41         # Load-cell paper §III: 150 mN·m peak / 34 mN·m/A
  max_voltage: 24.0         # Load-cell paper §III: 24 V motor
  drive: current            # Load-cell paper §III: digital PID current control
  current_kp: 10.0          # ASSUMPTION: current loop of a few kHz bandwidth
  current_ki: 1.0e5         # ASSUMPTION: with the parameter above
  effects: []
sensors:
  counts_per_rev: 8192      # Load-cell paper §III: AMT102 2048 ppr, quadrature x4
  velocity_cutoff: 50.0     # ASSUMPTION: first-order filter on the backward difference
  torque_sensor: drum_load_cell   # Load-cell paper §II.A, Fig. 2: F = tau_b / r
  torque_sensor_bandwidth: 140.0  # Load-cell paper §III Experiment 1: 140 Hz cut-off
  torque_sensor_noise: 0.0015     # ASSUMPTION: ~1.4 % of 110 mN·m (Load-cell paper Fig. 3 uses 5 % in simulation)
  torque_sensor_offset: 0.004     # ASSUMPTION: pretension (Load-cell paper §II.A); removed by averaging in §III
  user_torque_sensor: false
  effects: [sensor_lowpass, sensor_offset]
hand:                       # ASSUMPTION: fingers on a 30 mm knob (docs/design.md, hand impedance, scaled by r^2)
  inertia: 2.7e-4           # ASSUMPTION: 0.3 kg equivalent at 30 mm
  grip_stiffness: 2.0       # ASSUMPTION: hand group above
  grip_damping: 0.01        # ASSUMPTION: hand group above
  arm_damping: 0.006        # 6 N·s/m at 30 mm (docs/design.md, hand impedance: 5.5-6.5 N·s/m)
  arm_stiffness: 0.1        # 110 N/m at 30 mm (docs/design.md, hand impedance: 30-135 N/m)
published:                  # Load-cell paper §III
  walls_N_m_per_rad: [0.4, 0.8]
  brake_beta_per_s: 5.0
  load_cell_bandwidth_Hz: 140.0
