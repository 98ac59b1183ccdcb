# The standard scenario set of `hapticgym leaderboard`: every baseline runs every
# scenario on every preset whose sensors it needs, with the same fixed, seeded users.
# Torques are not given here: the env scales the scripted user's torques to the preset's brake
# (envs/hybrid.py USER_TORQUE_REFERENCE), and wall/spring stiffness is drawn per episode from the
# preset's published range (envs/hybrid.py default_stiffness_range) with the episode's seed.
name: standard
presets: [dills_particle, rossa_loadcell, rossa_mr]
users:
  # Each seed is one user: hand impedance x U(0.8, 1.25), approach/press/pull torques and
  # ramp/hold/release durations drawn from envs/users.py UserParams ranges (docs/design.md, device physics).
  seeds: [1000, 1001, 1002, 1003, 1004, 1005]
  quick: 2                      # `--quick` keeps the first 2 users
scenarios:
  wall:                         # Load-cell paper Fig. 6 / Dills et al. Fig. 7: press into a wall, release
    virtual: {kind: wall}
    user: {protocol: press_hold_release}
  spring:                       # Rossa, Lozada & Micaelli §2: "an angular spring ... the most critical case"
    virtual: {kind: spring}
    user: {protocol: press_hold_release}
  button:                       # Dills et al. Fig. 10 button profile
    virtual: {kind: button}
    user: {protocol: press_hold_release}
  free_space:                   # transparency, Dills et al. §III.C
    virtual: {kind: free}
    user: {protocol: free_space, duration: 1.5}
    quick_user: {duration: 1.0}
  chirp:                        # bandwidth, Dills et al. Fig. 8 (chirp on a virtual spring)
    full_only: true             # skipped by --quick
    virtual: {kind: spring, position: 0.0}
    user: {protocol: chirp, duration: 6.0, chirp_f0: 0.5, chirp_f1: 100.0}
    chirp_amplitude: 0.05       # ASSUMPTION: chirp torque = 5 % of the rated brake torque
