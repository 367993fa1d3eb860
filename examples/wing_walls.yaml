# Do wing walls make the reference office safer? The office as designed, the office with the ten
# wing walls of examples/office_wing_walls.yaml, and a length sweep of one wing wall at the lobby.
#
#     asi-design batch examples/wing_walls.yaml                        # the shipped PPO shooter
#     asi-design batch examples/wing_walls.yaml --shooter greedy --runs 100
#
# Wing walls work by breaking lines of sight, so the batch turns on the simulator's sight
# exposure (sim.track_exposure): every stored run then carries exposure_s (occupant-seconds in
# the shooter's view) and visible_area_m2 (the floor it could see); see docs/plugins.md.
# Paths are relative to this file; docs/usage.md has every key.
asi_batch: 1
name: Office wing walls
base: ../layouts/office.yaml
runs: 100
seed: 0
preset: default
sim: {track_exposure: true}
variants:
  - name: no wing walls

  - name: wing walls
    elements:
      # the lobby mouth: 2 m stubs from both lobby side walls (opening 10 m -> 6 m)
      - {kind: wing_wall, at: [16, 53], length: 2.0, angle: 0}
      - {kind: wing_wall, at: [26, 53], length: 2.0, angle: 180}
      # the wing corridors: 0.9 m stubs, alternating sides, at the junctions
      - {kind: wing_wall, at: [21, 48], length: 0.9, angle: 0}
      - {kind: wing_wall, at: [23, 40], length: 0.9, angle: 180}
      - {kind: wing_wall, at: [21, 34], length: 0.9, angle: 0}
      - {kind: wing_wall, at: [39, 48], length: 0.9, angle: 180}
      - {kind: wing_wall, at: [37, 40], length: 0.9, angle: 0}
      - {kind: wing_wall, at: [39, 34], length: 0.9, angle: 180}
      # the main corridor, between doors
      - {kind: wing_wall, at: [10, 51], length: 0.9, angle: 90}
      - {kind: wing_wall, at: [48.5, 53], length: 0.9, angle: -90}

  # One wing wall from the lobby's east side wall along its mouth, 0 to 3 m long (0 adds
  # nothing: the sweep's own baseline). Expands to "lobby wing wall (length=0)" ... "(length=3)".
  # A sweep varies one key path per axis and takes every combination of several, so lengths of
  # several walls cannot be swept together in step; list such variants one by one instead.
  - name: lobby wing wall
    elements:
      - {kind: wing_wall, at: [26, 53], length: 2.0, angle: 180}
    sweep:
      elements[0].length: [0, 1, 2, 3]
