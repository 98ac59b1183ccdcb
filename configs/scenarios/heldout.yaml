# Held-out users for agents trained on the standard scenarios: other seeds and wider user
# ranges (hand impedance, timing) than envs/users.py's defaults. Same scenario kinds.
name: heldout
presets: [dills_particle, rossa_loadcell, rossa_mr]
users:
  seeds: [9000, 9001, 9002, 9003, 9004, 9005]
  quick: 2
scenarios:
  wall:
    virtual: {kind: wall}
    # ASSUMPTION: hand impedance 0.6-1.5 x the preset's hand, faster and slower releases
    user: {protocol: press_hold_release, hand_scale: [0.6, 1.5], ramp_time: [0.05, 0.4],
           hold_time: [0.1, 0.8], release_time: [0.05, 0.6]}
  spring:
    virtual: {kind: spring}
    user: {protocol: press_hold_release, hand_scale: [0.6, 1.5], ramp_time: [0.05, 0.4],
           hold_time: [0.1, 0.8], release_time: [0.05, 0.6]}
  button:
    virtual: {kind: button}
    user: {protocol: press_hold_release, hand_scale: [0.6, 1.5], release_time: [0.05, 0.6]}
  free_space:
    virtual: {kind: free}
    user: {protocol: free_space, duration: 1.5, amplitude: [0.2, 0.8], frequency: [0.3, 2.5]}
    quick_user: {duration: 1.0}
