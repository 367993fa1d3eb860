# An L-shaped clinic, drawn by hand: a plan the procedural generator does not make (one large
# waiting hall at the corner of the L, many small exam rooms on 2 m corridors, an open nurses'
# station, a vestibule exit off the corridor, furniture in the hall).
#
# Coordinates are metres, x east, y north; the outline is the exterior wall's outer face.
#   East wing   x 0..56, y 0..16; north wing x 0..16, y 16..48: 1,408 m2 of floor.
#   Waiting hall x 0..16, y 0..16 (main entrance on the west facade, reception counter, chairs)
#   East corridor  y 7..9, x 16..56 (exit-1 at its east end): exam rooms 4 m wide on both sides,
#                  the open nurses' station (x 28..32, north side), the locked medication room and
#                  radiology at the east end
#   North corridor x 7..9, y 16..48 (exit-2 at its north end): consulting rooms both sides, the
#                  stair vestibule with exit-3 (x 0..7, y 28..32), the staff room (y 40..48, east)
asi_layout: 1
name: L-shaped clinic
units: m

footprint:
  outline: [[0, 0], [56, 0], [56, 16], [16, 16], [16, 48], [0, 48]]

wall_thickness: {exterior: 0.3, interior: 0.15}

walls:
  # the waiting hall's sides onto the two corridors
  - [[16, 0], [16, 7]]
  - [[16, 9], [16, 16]]
  - [[0, 16], [7, 16]]
  - [[9, 16], [16, 16]]
  # east corridor
  - [[16, 7], [56, 7]]
  - [[16, 9], [28, 9]]
  - [[32, 9], [56, 9]]
  - [[20, 0], [20, 7]]
  - [[24, 0], [24, 7]]
  - [[28, 0], [28, 7]]
  - [[32, 0], [32, 7]]
  - [[36, 0], [36, 7]]
  - [[40, 0], [40, 7]]
  - [[44, 0], [44, 7]]
  - [[48, 0], [48, 7]]
  - [[20, 9], [20, 16]]
  - [[24, 9], [24, 16]]
  - [[28, 9], [28, 16]]
  - [[32, 9], [32, 16]]
  - [[36, 9], [36, 16]]
  - [[40, 9], [40, 16]]
  - [[48, 9], [48, 16]]
  # north corridor
  - [[7, 16], [7, 48]]
  - [[9, 16], [9, 48]]
  - [[0, 20], [7, 20]]
  - [[0, 24], [7, 24]]
  - [[0, 28], [7, 28]]
  - [[0, 32], [7, 32]]
  - [[0, 36], [7, 36]]
  - [[0, 40], [7, 40]]
  - [[0, 44], [7, 44]]
  - [[9, 20], [16, 20]]
  - [[9, 24], [16, 24]]
  - [[9, 28], [16, 28]]
  - [[9, 32], [16, 32]]
  - [[9, 36], [16, 36]]
  - [[9, 40], [16, 40]]

doors:
  # east corridor, south side
  - {at: [18, 7], width: 0.9}
  - {at: [22, 7], width: 0.9}
  - {at: [26, 7], width: 0.9}
  - {at: [30, 7], width: 0.9}
  - {at: [34, 7], width: 0.9}
  - {at: [38, 7], width: 0.9}
  - {at: [42, 7], width: 0.9}
  - {at: [46, 7], width: 0.9}
  - {at: [52, 7], width: 1.2}
  # east corridor, north side
  - {at: [18, 9], width: 0.9}
  - {at: [22, 9], width: 0.9}
  - {at: [26, 9], width: 0.9}
  - {at: [34, 9], width: 0.9}
  - {at: [38, 9], width: 0.9}
  - {at: [44, 9], width: 1.2}
  - {at: [52, 9], width: 1.4}
  # north corridor, west side (the vestibule's door is wide)
  - {at: [7, 18], width: 0.9}
  - {at: [7, 22], width: 0.9}
  - {at: [7, 26], width: 0.9}
  - {at: [7, 30], width: 1.6}
  - {at: [7, 34], width: 0.9}
  - {at: [7, 38], width: 0.9}
  - {at: [7, 42], width: 0.9}
  - {at: [7, 46], width: 0.9}
  # north corridor, east side
  - {at: [9, 18], width: 0.9}
  - {at: [9, 22], width: 0.9}
  - {at: [9, 26], width: 0.9}
  - {at: [9, 30], width: 0.9}
  - {at: [9, 34], width: 0.9}
  - {at: [9, 38], width: 0.9}
  - {at: [9, 44], width: 1.0}

exits:
  - {id: entrance, role: main_entrance, at: [0, 8], width: 2.4}
  - {id: exit-1, at: [56, 8], width: 1.2}
  - {id: exit-2, at: [8, 48], width: 1.2}
  - {id: exit-3, at: [0, 30], width: 1.2}

hiding_places:
  - {id: medication-room, area: [[49, 1], [55, 1], [55, 6], [49, 6]], capacity: 8, protected: true}
  - {id: radiology, area: [[49, 10], [55, 10], [55, 15], [49, 15]], capacity: 10}
  - {id: staff-room, area: [[10, 41], [15, 41], [15, 47], [10, 47]], capacity: 15}

obstacles:
  # reception counter and a row of waiting chairs: in the way, but one sees over them
  - {area: [[5, 11], [12, 11], [12, 12], [5, 12]], blocks_sight: false}
  - {area: [[6, 3], [13, 3], [13, 3.6], [6, 3.6]], blocks_sight: false}

shooter_spawn: {center: [2.5, 8], size: [4, 4]}
occupants: {count: 90}
