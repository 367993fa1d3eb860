# A design question as a batch: does a wing wall beside the lobby, or a lockable conference room,
# change how the reference office fares? Run it with
#
#     asi-design batch examples/office_batch.yaml            # shooter: the shipped PPO model
#     asi-design batch examples/office_batch.yaml --shooter greedy --runs 30
#
# Paths are relative to this file. See docs/usage.md for every key.
asi_batch: 1
name: Office, lobby wing wall and lockable rooms
base: ../layouts/office.yaml
runs: 100
seed: 0
preset: default
variants:
  - name: as designed
  - name: exit-5 blocked
    blocked: [exit-5]
  - name: lobby wing wall
    elements:
      - {kind: wing_wall, at: [21, 53], length: 2.0, angle: 90}
    sweep:                        # block style: [ ] in a key need quotes inside { }
      elements[0].length: [1.0, 3.0]
  - name: conference room locks
    elements:
      - {kind: lockable_room, hiding_place: hide-3, delay: 10}
