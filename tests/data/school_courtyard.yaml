# A courtyard school, drawn by hand: a plan the procedural generator does not make (its bars are
# double-loaded corridors; here single-loaded galleries ring a courtyard, with a gym, a library
# and an entrance lobby that opens onto the gallery).
#
# Coordinates are metres, x east, y north; the outline is the exterior wall's outer face.
#   64 x 50 m outline around a 32 x 26 m courtyard (x 16..48, y 12..38): 2,368 m2 of floor.
#   South gallery   y 9..12, the whole width (exit-1 west, exit-2 east)
#   North gallery   y 38..41, the whole width (exit-3 west, exit-4 east)
#   West gallery    x 13..16 and east gallery x 48..51, along the courtyard
#   South row       y 0..9: six classrooms and the entrance lobby (x 24..40, open to the gallery)
#   North row       y 41..50: eight classrooms; two of them lock (protected hiding places)
#   West            x 0..13, y 12..38: the gym (two double doors onto the west gallery, exit-5)
#   East            x 51..64: a classroom (y 12..25) and the library (y 25..38, a hiding place)
asi_layout: 1
name: Courtyard school
units: m

footprint:
  outline: [[0, 0], [64, 0], [64, 50], [0, 50]]
  holes:
    - [[16, 12], [48, 12], [48, 38], [16, 38]]

wall_thickness: {exterior: 0.3, interior: 0.15}

walls:
  # south row against the south gallery (the lobby x 24..40 stays open)
  - [[0, 9], [24, 9]]
  - [[40, 9], [64, 9]]
  - [[8, 0], [8, 9]]
  - [[16, 0], [16, 9]]
  - [[24, 0], [24, 9]]
  - [[40, 0], [40, 9]]
  - [[48, 0], [48, 9]]
  - [[56, 0], [56, 9]]
  # north row against the north gallery
  - [[0, 41], [64, 41]]
  - [[8, 41], [8, 50]]
  - [[16, 41], [16, 50]]
  - [[24, 41], [24, 50]]
  - [[32, 41], [32, 50]]
  - [[40, 41], [40, 50]]
  - [[48, 41], [48, 50]]
  - [[56, 41], [56, 50]]
  # the gym
  - [[0, 12], [13, 12], [13, 38], [0, 38]]
  # east classroom and library
  - [[64, 12], [51, 12], [51, 38], [64, 38]]
  - [[51, 25], [64, 25]]

doors:
  # south classrooms onto the gallery
  - {at: [4, 9], width: 1.0}
  - {at: [12, 9], width: 1.0}
  - {at: [20, 9], width: 1.0}
  - {at: [44, 9], width: 1.0}
  - {at: [52, 9], width: 1.0}
  - {at: [60, 9], width: 1.0}
  # north classrooms onto the gallery
  - {at: [4, 41], width: 1.0}
  - {at: [12, 41], width: 1.0}
  - {at: [20, 41], width: 1.0}
  - {at: [28, 41], width: 1.0}
  - {at: [36, 41], width: 1.0}
  - {at: [44, 41], width: 1.0}
  - {at: [52, 41], width: 1.0}
  - {at: [60, 41], width: 1.0}
  # gym double doors
  - {at: [13, 18], width: 2.0}
  - {at: [13, 32], width: 2.0}
  # east classroom and library
  - {at: [51, 18.5], width: 1.0}
  - {at: [51, 31.5], width: 1.6}

exits:
  - {id: entrance, role: main_entrance, at: [32, 0], width: 3.0}
  - {id: exit-1, at: [0, 10.5], width: 1.8}
  - {id: exit-2, at: [64, 10.5], width: 1.8}
  - {id: exit-3, at: [0, 39.5], width: 1.8}
  - {id: exit-4, at: [64, 39.5], width: 1.8}
  - {id: exit-5, at: [0, 25], width: 2.0}

hiding_places:
  - {id: library, area: [[52, 26], [63, 26], [63, 37], [52, 37]], capacity: 40}
  - {id: classroom-n3, area: [[17, 42], [23, 42], [23, 49], [17, 49]], capacity: 30, protected: true}
  - {id: classroom-n6, area: [[41, 42], [47, 42], [47, 49], [41, 49]], capacity: 30, protected: true}

obstacles:
  # the library's shelves: block walking and sight
  - {area: [[54, 28], [55, 28], [55, 35], [54, 35]]}
  - {area: [[58, 28], [59, 28], [59, 35], [58, 35]]}

shooter_spawn: {center: [32, 2.5], size: [4, 4]}
occupants: {count: 160}
