# Wearable cam-forearm device of Ge et al.
# Motor/servo numbers here; the cam and forearm geometry are read by the cam env (section cam).
# Every number cites its paper by key (docs/references.md: §, eq., figure) or is marked ASSUMPTION with its reason.
name: ge_cam
description: >-
  SG90 micro servo (DC motor + 20:1 gear set) turning a cam against the forearm; phase-shift
  (position) PID outer loop around a current PI inner loop (Ge et al. §2.3).
control_rate: 1000.0        # ASSUMPTION: servo controller rate (not printed)
substeps: 4                 # ASSUMPTION
computational_delay: false
moment_arm: 0.028           # Ge et al. eq. 5: L = 0.028 m, cam profile to cam centre
mechanics:
  inertia: 4.0e-4           # Ge et al. §2.3: J_m^(out) = J / K^2 = 4.0e-4 kg·m²
  # B of eq. 7 is not printed. ASSUMPTION (criterion, not tuned to the loops): gear/bearing
  # viscous loss small against the electrical damping Cm*N*eta*Ce*N/R = 0.017 N·m·s/rad, chosen
  # so the no-load speed at 4.8 V, Cm*N*eta*(V/R) / (B + 0.017) = 9.9 rad/s = 0.106 s/60 deg,
  # is within 6 % of the SG90 datasheet 0.1 s/60 deg. k_theta of eq. 7 is not a parameter: it
  # is the linearised cam-tissue contact stiffness (envs/device/cam.py, zero in free space).
  viscous_damping: 1.0e-3   # ASSUMPTION: criterion in the comment above
  max_angle: 6.3            # valid range of the simulation (blow-up detection)
  max_speed: 100.0          # valid range of the simulation (blow-up detection)
  effects: [viscous_damping]
brake:                      # ASSUMPTION: no brake in Ge et al.; a small particle brake for the hybrid variant
  rated_torque: 0.15        # ASSUMPTION: hybrid variant only
  rated_current: 0.2        # ASSUMPTION: hybrid variant only
  qs_poly: [1.0, 0.0, 0.0]  # ASSUMPTION: hybrid variant only
  magnetic_hysteresis_width: 0.0  # ASSUMPTION: hybrid variant only
  coil_model: first_order
  coil_time_constant: 0.05  # ASSUMPTION: hybrid variant only
  drag_torque: 0.002        # ASSUMPTION: hybrid variant only
  effects: [electrical_lag, coulomb_drag, torque_saturation]
motor:
  # Ge et al. eq. 6-7 print Ce = 1.2 V·s/rad and Cm = 0.2 N·cm/A = 0.002 N·m/A; an ideal DC
  # motor has Ce = Cm in SI, and the two differ by 600x. We use Ce = Cm = 0.023 (SI), the value
  # implied by SG90 stall torque (~0.18 N·m at 4.8 V through N = 20, eta = 0.8) and no-load speed
  # (~0.1 s/60 deg): ASSUMPTION, see README.
  torque_constant: 0.023    # ASSUMPTION: see the note above
  back_emf_constant: 0.023  # ASSUMPTION: see the note above
  resistance: 10.0          # Ge et al. eq. 6: R = 10 Ohm
  inductance: 3.0e-4        # Ge et al. eq. 6: L = 3e-4 H
  ratio: 20.0               # Ge et al. eq. 7: K = 0.05 (output/motor), eq. 5: N = 20
  efficiency: 0.8           # Ge et al. eq. 5: eta = 0.8
  max_current: 0.8          # ASSUMPTION: SG90 driver limit
  max_voltage: 4.8          # ASSUMPTION: SG90 nominal 4.8 V supply
  drive: voltage            # Ge et al. §2.3: dual loop closes current and position loops around v
  current_kp: 2.6           # Ge et al. §2.3: current-loop PI Kp = 2.6 (used by ServoDualLoop)
  current_ki: 0.8           # Ge et al. §2.3: current-loop PI Ki = 0.8
  effects: []
sensors:
  counts_per_rev: 4096      # ASSUMPTION: servo potentiometer digitised at 12 bit
  velocity_cutoff: 50.0     # ASSUMPTION: with the parameter above
  torque_sensor: none
  user_torque_sensor: false
  effects: []
hand:                       # the forearm is a contact in the cam env; here a light strap coupling
  inertia: 1.0e-4           # ASSUMPTION: hand group above
  grip_stiffness: 0.0       # ASSUMPTION: hand group above
  grip_damping: 0.0         # ASSUMPTION: hand group above
  arm_damping: 0.0          # ASSUMPTION: hand group above
  arm_stiffness: 0.0        # ASSUMPTION: hand group above
servo:                      # Ge et al. §2.3
  position_pid: {kp: 9.7, ki: 38.7, kd: 0.05}
  current_pi: {kp: 2.6, ki: 0.8}
cam:                        # Ge et al. §2.2.2, eq. 1-5; read by envs/device/cam.py (CamParams)
  ellipse_a: 20.0           # Ge et al. §2.2.2: forearm ellipse semi-major axis (dimensionless)
  ellipse_b: 15.0           # Ge et al. §2.2.2: semi-minor axis (dimensionless)
  parabola_p: 3.3           # Ge et al. eq. 1
  parabola_q: 13.8          # Ge et al. eq. 1
  base_radius: 0.011        # Ge et al. eq. 2: l0 = 11 mm, radius of the cam base circle
  scale_mm: 0.0             # ASSUMPTION: 0 = base circle tangent to the parabola (0.934 mm/unit), see cam.py
  first_contact_deg: 38.0   # Ge et al. §2.2.2: first contact of the short end at 38 deg
  long_end_length: 0.028    # Ge et al. eq. 5: L = 0.028 m
  arc_points: 121           # numerical: polygon vertices per parabolic arc
  ellipse_points: 360       # numerical: polygon vertices on the lower half of the forearm (0.5 deg)
  tissue_modulus: 1.2e+5    # Ge et al. eq. 3: E = 0.12 MPa
  tissue_area: 1.0e-4       # Ge et al. eq. 3: A = 100 mm²
  tissue_thickness: 1.1e-3  # Ge et al. eq. 3: L = 1.1 mm (k = E A / L = 10.9 N/mm; the paper prints 11.2)
  stiffness_override: 0.0   # Ge et al. eq. 3: 0 uses E A / L; 11.2e3 reproduces the printed k
  friction: 0.25            # Ge et al. eq. 4: mu
  slip_velocity: 1.0e-3     # ASSUMPTION: Coulomb friction regularised over 1 mm/s of slip
  nominal_load_torque: 1.5e-3  # Ge et al. §2.3: tau_load,nom = 0.15 N·cm
  long_end:                 # Ge et al. eq. 5 as printed
    torque_constant: 0.39   # Ge et al. eq. 5: k_t = 0.39 N·m/A
    gear_ratio: 20.0        # Ge et al. eq. 5: N = 20
    efficiency: 0.8         # Ge et al. eq. 5: eta = 0.8
    lever: 0.028            # Ge et al. eq. 5: L = 0.028 m
    resistance: 20.0        # Ge et al. eq. 5: R = 20 Ohm
published:                  # Ge et al. §3
  force_at_90_7_deg_N: 32.37
  force_at_59_4_deg_N: 11.57
  force_at_60_1_deg_N: 11.86
  first_contact_deg: 38.0
