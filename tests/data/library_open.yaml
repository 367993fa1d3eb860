# An open-plan library, drawn by hand: a plan the procedural generator does not make (no
# corridor serves most of the floor: one open hall with long book stacks that block sight, reading
# tables one sees over, an enclosed children's room, and staff offices along a back corridor).
#
# Coordinates are metres, x east, y north; the outline is the exterior wall's outer face.
#   48 x 30 m: 1,440 m2 of floor.
#   Hall           y 0..22: main entrance in the south facade (x 20), exit-1 west, exit-2 east;
#                  six stacks x 28..44 (y 4..19), reading tables west of them
#   Children's room x 0..12, y 0..10 (a hiding place; one door onto the hall)
#   Back corridor  y 22..24 (exit-3 west, exit-4 east), open to the hall over x 20..28
#   Offices        y 24..30: five offices and the meeting room (x 40..48, locks: protected)
asi_layout: 1
name: Open-plan library
units: m

footprint:
  outline: [[0, 0], [48, 0], [48, 30], [0, 30]]

wall_thickness: {exterior: 0.3, interior: 0.15}

walls:
  - [[0, 22], [20, 22]]
  - [[28, 22], [48, 22]]
  - [[0, 24], [48, 24]]
  - [[8, 24], [8, 30]]
  - [[16, 24], [16, 30]]
  - [[24, 24], [24, 30]]
  - [[32, 24], [32, 30]]
  - [[40, 24], [40, 30]]
  - [[0, 10], [12, 10], [12, 0]]

doors:
  - {at: [4, 24], width: 0.9}
  - {at: [12, 24], width: 0.9}
  - {at: [20, 24], width: 0.9}
  - {at: [28, 24], width: 0.9}
  - {at: [36, 24], width: 0.9}
  - {at: [44, 24], width: 1.0}
  - {at: [12, 6], width: 1.2}

exits:
  - {id: entrance, role: main_entrance, at: [20, 0], width: 2.4}
  - {id: exit-1, at: [0, 16], width: 1.2}
  - {id: exit-2, at: [48, 11], width: 1.2}
  - {id: exit-3, at: [0, 23], width: 1.2}
  - {id: exit-4, at: [48, 23], width: 1.2}

hiding_places:
  - {id: childrens-room, area: [[1, 1], [11, 1], [11, 9], [1, 9]], capacity: 25}
  - {id: meeting-room, area: [[41, 25], [47, 25], [47, 29], [41, 29]], capacity: 12, protected: true}

obstacles:
  # book stacks: block walking and sight
  - {area: [[28, 4], [44, 4], [44, 4.6], [28, 4.6]]}
  - {area: [[28, 7], [44, 7], [44, 7.6], [28, 7.6]]}
  - {area: [[28, 10], [44, 10], [44, 10.6], [28, 10.6]]}
  - {area: [[28, 13], [44, 13], [44, 13.6], [28, 13.6]]}
  - {area: [[28, 16], [44, 16], [44, 16.6], [28, 16.6]]}
  - {area: [[28, 19], [44, 19], [44, 19.6], [28, 19.6]]}
  # reading tables: in the way, but one sees over them
  - {area: [[15, 8], [23, 8], [23, 9.2], [15, 9.2]], blocks_sight: false}
  - {area: [[15, 13], [23, 13], [23, 14.2], [15, 14.2]], blocks_sight: false}
  - {area: [[4, 14], [10, 14], [10, 15.2], [4, 15.2]], blocks_sight: false}
  - {area: [[4, 18], [10, 18], [10, 19.2], [4, 19.2]], blocks_sight: false}

shooter_spawn: {center: [20, 2.5], size: [4, 4]}
occupants: {count: 100}
