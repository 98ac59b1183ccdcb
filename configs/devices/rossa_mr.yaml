# 1-DOF hybrid interface of Rossa, Lozada & Micaelli.
# Every number cites its paper by key (docs/references.md: §, eq., figure) or is marked ASSUMPTION with its reason.
name: rossa_mr
description: >-
  MR brake (Lord RD2087, 400 mN·m) and Maxon RE40 (54 mN·m nominal) linked in parallel through a
  flexible coupling, torque transducer between handle and brake, 4096-ppr encoder, analog PI
  force loops (Rossa, Lozada & Micaelli §2, Fig. 2).
control_rate: 1000.0        # ASSUMPTION: 8051F120 microcontroller, sample period T not printed
substeps: 2                 # ASSUMPTION
computational_delay: false
moment_arm: 0.05            # ASSUMPTION: handle radius
mechanics:
  inertia: 1.5e-4           # ASSUMPTION: RE40 rotor (~1.4e-5) + MR brake rotor + handle
  viscous_damping: 5.0e-4   # ASSUMPTION: Rossa, Lozada & Micaelli §2 names viscous friction b (value not printed)
  max_angle: 6.0            # valid range of the simulation (blow-up detection)
  max_speed: 200.0          # valid range of the simulation (blow-up detection)
  effects: [viscous_damping]
brake:
  rated_torque: 0.400       # Rossa, Lozada & Micaelli §2: Lord RD2087, 400 mN·m
  rated_current: 1.0        # ASSUMPTION: RD2087-class 12 V coil
  qs_poly: [0.4, 1.0, -0.4] # ASSUMPTION: MR saturation shape
  magnetic_hysteresis_width: 0.03          # ASSUMPTION: MR fluid remanence is small
  magnetic_hysteresis_current_width: 0.1  # ASSUMPTION: with the parameter above
  coil_model: pi_loop       # Rossa, Lozada & Micaelli §2: analog PI force loops (as Dills et al. eq. 2)
  coil_resistance: 5.0      # ASSUMPTION
  coil_inductance: 0.1      # ASSUMPTION
  amp_kp: 50.0              # ASSUMPTION
  amp_ki: 5.0e3             # ASSUMPTION: with the parameter above
  amp_max_voltage: 12.0     # ASSUMPTION
  drag_torque: 0.01         # ASSUMPTION: MR off-state drag
  dahl_stiffness: 50.0      # not used by the preset (Karnopp, Rossa, Lozada & Micaelli eq. 3 logic)
  effects: [electrical_lag, magnetic_hysteresis, coulomb_drag, torque_saturation]
motor:
  torque_constant: 0.0302   # ASSUMPTION: Maxon RE40 24 V winding
  back_emf_constant: 0.0302 # SI: Ce = Cm
  resistance: 0.3           # ASSUMPTION
  inductance: 8.0e-5        # ASSUMPTION
  ratio: 1.0                # Rossa, Lozada & Micaelli §2: linked in parallel (flexible coupling)
  max_current: 3.58         # ASSUMPTION: 2 x 54 mN·m nominal (Rossa, Lozada & Micaelli §2) for transients
  max_voltage: 24.0         # ASSUMPTION: with the parameter above
  drive: current            # Rossa, Lozada & Micaelli §2: analog PI force loop
  current_kp: 3.0           # ASSUMPTION: with the parameter above
  current_ki: 3.0e4         # ASSUMPTION: with the parameter above
  effects: []
sensors:
  counts_per_rev: 16384     # Rossa, Lozada & Micaelli §2: 4096 ppr, quadrature x4
  velocity_cutoff: 50.0     # ASSUMPTION
  torque_sensor: none
  user_torque_sensor: true  # Rossa, Lozada & Micaelli §2: Sensor Developments 01324 between handle and brake
  user_torque_noise: 0.001  # ASSUMPTION
  effects: []
hand:                       # ASSUMPTION: hand on a 50 mm handle
  inertia: 1.0e-3           # ASSUMPTION: hand group above
  grip_stiffness: 4.0       # ASSUMPTION: hand group above
  grip_damping: 0.02        # ASSUMPTION: hand group above
  arm_damping: 0.015        # ASSUMPTION: 6 N·s/m at 50 mm
  arm_stiffness: 0.2        # ASSUMPTION: 80 N/m at 50 mm
published:                  # Rossa, Lozada & Micaelli §3-§5
  brake_rated_N_m: 0.4
  motor_nominal_N_m: 0.054
