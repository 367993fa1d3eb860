# A plan with a misspelt design element kind (`wing_wal`): `asi-design validate` and every
# simulating command refuse it with one line naming the file and the key path (docs/usage.md).
asi_layout: 1
name: Small box, misspelt element
footprint:
  outline: [[0, 0], [20, 0], [20, 10], [0, 10]]
walls:
  - [[10, 0], [10, 10]]
doors:
  - {at: [10, 5], width: 1.0}
exits:
  - {id: entrance, role: main_entrance, at: [0, 5], width: 2.0}
  - {id: exit-1, at: [15, 0], width: 1.0}
hiding_places:
  - {id: hide-1, area: [[12, 6], [16, 6], [16, 9], [12, 9]], capacity: 5}
occupants: {count: 10}
elements:
  - {kind: wing_wal, at: [5, 5], length: 2.0, angle: 90}
