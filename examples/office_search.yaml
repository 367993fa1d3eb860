# A design search on the reference office (layouts/office.yaml): where would a wing wall, a
# lockable room, a wider door or one more exit cut harm most, within a budget of 30,000?
#
#   asi-design search examples/office_search.yaml --trials 20 --out reports/office-search
#
# Costs are in the user's unit (here: an order-of-magnitude guess in dollars). docs/search.md
# explains every key, how the race decides the run counts and what the report shows.
asi_search: 1
name: Reference office, what to change
base: ../layouts/office.yaml
seed: 0
shooter: ppo
objectives: [harm_rate]
budget: 30000
precision: 3          # the recommended designs' paired 95 % CI half-width, in points
top: 3
racing: {start: 20, step: 20, max_runs: 200, final_max_runs: 600}
constraints: {ibc_occupant_limit: true, min_exit_width: 0.8}
changes:
  - name: lobby wing wall
    element: wing_wall
    places: {lobby-west: [16, 53], lobby-east: [26, 53]}      # the lobby's mouth onto the main corridor
    params: {length: [0.9, 2.5], angle: {choices: [0, 180]}}
    cost: 2500
  - name: wing corridor wall
    element: wing_wall
    places:
      west-wing-north: [21, 48]
      west-wing-middle: [23, 40]
      east-wing-north: [39, 48]
      east-wing-middle: [37, 40]
    params: {length: [0.6, 0.9], angle: {choices: [0, 180]}}
    cost: 1500
  - name: lock a room
    lockable_room: [hide-1, hide-2, hide-3, hide-4]
    cost: 4000
  - name: wider door
    door_width: [door-3, door-9, door-10]                      # conference room, the two open offices
    width: [1.2, 2.0]
    cost: 1200
  - name: one more exit
    add_exit:
      south-wing-east-facade: [[45, 5], [45, 40]]
      north-block-west-facade: [[0, 45], [0, 50]]
    width: [0.9, 1.8]
    cost: 25000
    excludes: [lock a room]
