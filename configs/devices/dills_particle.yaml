# Handheld hybrid device of Dills et al.
# Every number cites its paper by key (docs/references.md: §, eq., figure, table) or is marked ASSUMPTION with its reason.
name: dills_particle
description: >-
  Placid B1 particle brake and Maxon DCX22S (ironless) in parallel through a 9.3:1 cable drive,
  65536-CPT encoder, ATI Nano43 brake-torque sensor, 5 kHz (Dills et al. §II, §III).
control_rate: 5000.0        # Dills et al. Fig. 7 and Fig. 10: f_s = 5000 Hz
substeps: 4                 # ASSUMPTION: 20 kHz physics resolves the Dahl pre-sliding stiffness
computational_delay: false  # ASSUMPTION: not reported
moment_arm: 0.0889          # Dills et al. Table II footnote: 3.5 in moment arm to the finger
mechanics:
  inertia: 1.3e-4           # ASSUMPTION: DCX22S rotor ~4.3 g·cm² and B1 rotor ~10 g·cm² times 9.3², plus handle
  viscous_damping: 1.0e-3   # ASSUMPTION: "nearly lossless" cable drive (Dills et al. §II), bearings
  max_angle: 3.0            # valid range of the simulation (blow-up detection)
  max_speed: 100.0          # valid range of the simulation (blow-up detection)
  effects: [viscous_damping]
brake:
  rated_torque: 1.05        # Load-cell paper §III/Placid B1 class: ~0.113 N·m at the brake, x 9.3 (Dills et al. §II); ~11.8 N at 3.5 in (Table II: 10-20 N)
  rated_current: 0.29       # ASSUMPTION: 24 V coil of ~7 W
  qs_poly: [0.3, 1.2, -0.5] # ASSUMPTION: shape of Dills et al. Fig. 12a (coefficients not printed)
  magnetic_hysteresis_width: 0.06          # ASSUMPTION: gap of Dills et al. Fig. 12a
  magnetic_hysteresis_current_width: 0.15  # ASSUMPTION: minor-loop transition, Fig. 12b
  coil_model: pi_loop       # Dills et al. eq. 2: Copley JSP-090-10 PI current loop on the coil
  coil_resistance: 83.0     # ASSUMPTION: 24 V / 0.29 A
  coil_inductance: 0.4      # ASSUMPTION: particle-brake coil
  amp_kp: 300.0             # ASSUMPTION: gains of eq. 2 (not printed)
  amp_ki: 3.0e4             # ASSUMPTION: with the parameter above
  amp_max_voltage: 24.0     # ASSUMPTION: 24 V brake supply
  drag_torque: 0.02         # ASSUMPTION: latent friction, ~0.22 N at 3.5 in before compensation (Fig. 9a)
  dahl_stiffness: 350.0     # ASSUMPTION: saturation within ~3 mrad at the output (Dills et al. Fig. 3a)
  dahl_alpha: 1.0           # ASSUMPTION: classic Dahl shape (alpha not printed in eq. 1)
  effects: [electrical_lag, magnetic_hysteresis, dahl_hysteresis, coulomb_drag, torque_saturation]
motor:
  torque_constant: 0.0213   # ASSUMPTION: Maxon DCX22S 24 V winding class
  back_emf_constant: 0.0213 # SI: Ce = Cm
  resistance: 2.3           # ASSUMPTION
  inductance: 1.0e-4        # ASSUMPTION: ironless winding
  ratio: 9.3                # Dills et al. §II: 9.3:1 cable transmission
  max_current: 4.5          # ASSUMPTION: peak, gives ~0.89 N·m = 10 N at 3.5 in (Table II symmetric range)
  max_voltage: 24.0         # ASSUMPTION: with the parameter above
  drive: current            # Dills et al. §I: impedance-type torque control
  current_kp: 8.0           # ASSUMPTION
  current_ki: 8.0e4         # ASSUMPTION: with the parameter above
  effects: []
sensors:
  counts_per_rev: 609485    # Dills et al. §II: 65536 CPT at the motor x 9.3
  velocity_cutoff: 200.0    # ASSUMPTION
  torque_sensor: brake_torque     # Dills et al. §II: ATI Nano43 brake-torque feedback
  torque_sensor_bandwidth: 500.0  # ASSUMPTION: filtered F/T signal
  torque_sensor_noise: 0.002      # ASSUMPTION: Nano43 resolution class at the output
  torque_sensor_offset: 0.0 # ASSUMPTION: with the parameter above
  user_torque_sensor: false
  effects: [sensor_lowpass]
hand:                       # ASSUMPTION: finger/hand grip at 3.5 in (docs/design.md, hand impedance; stiffness rises with grip)
  inertia: 8.0e-4           # ASSUMPTION: ~0.1 kg equivalent at 88.9 mm
  grip_stiffness: 8.0       # ASSUMPTION: ~1000 N/m grip at 88.9 mm
  grip_damping: 0.03        # ASSUMPTION: ~3.8 N·s/m
  arm_damping: 0.045        # ASSUMPTION: 5.7 N·s/m at 88.9 mm
  arm_stiffness: 0.6        # ASSUMPTION: 76 N/m at 88.9 mm
published:                  # Dills et al. Table II, Fig. 7, Fig. 9
  max_stable_wall_N_per_mm: {hybrid: 60.0, active_only: 30.0}
  hybrid_transition_N_per_mm: [20.0, 21.0]
  force_range_N: {symmetric: 10.0, combined: 20.0}
  transparency_N: [0.06, 0.15]
  bandwidth_Hz: 100.0
