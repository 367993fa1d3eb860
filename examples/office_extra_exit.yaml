# The reference office (layouts/office.yaml, copied) with one more exit, exit-7, in the south
# wing's east facade: a design variant for
#     asi-design compare layouts/office.yaml examples/office_wing_walls.yaml examples/office_extra_exit.yaml
# (docs/usage.md, "compare: designs side by side").
# The reference office: first floor of a two-wing office building, modelled on the study's
# building (Liu, Wu, Becerik-Gerber, Lucas: ~2,400 m2, multi-room offices and corridors, a main
# entrance and 6 exits, four hiding places, a larger south wing served by exits 5 and 6).
#
# Coordinates are metres, x east, y north; the origin is the south-west corner of the south
# wing's bounding box. Walls are centre lines; the outline is the outer face of the exterior wall.
#
#   North block  x 0..60, y 44..62  (60 x 18 m = 1,080 m2): lobby, offices, main corridor.
#   South wing   x 15..45, y 0..44  (30 x 44 m = 1,320 m2): two corridors around a core.
#
# Corridors (clear width ~1.85 m):
#   main corridor   y 51..53, the whole length of the north block (exit-1 west, exit-4 east)
#   west corridor   x 21..23, y 5..51  (directly below the lobby)
#   east corridor   x 37..39, y 5..51
#   middle cross    y 36..38, x 15..39 (exit-5 on the west facade)
#   south cross     y 5..7,   x 21..39 (exit-6 through the south vestibule)
#
# Walking from the entrance (through the lobby and corridors): exit-2 and exit-1 (west arm)
# ~26 m, exit-5 ~30 m, exit-3 ~39 m, exit-4 ~44 m, exit-6 ~66 m; see docs/office.md.
asi_layout: 1
name: Reference office, first floor
units: m

footprint:
  # A T: the north block on top of the narrower, deeper south wing. Counter-clockwise.
  outline:
    - [15, 0]
    - [45, 0]
    - [45, 44]
    - [60, 44]
    - [60, 62]
    - [0, 62]
    - [0, 44]
    - [15, 44]
  holes: []

wall_thickness: {exterior: 0.3, interior: 0.15}

walls:
  # --- north block ------------------------------------------------------------------------
  # Main corridor, north side. Open between x 16 and 26 (the lobby) and 45..47 (exit-3 passage).
  - [[0, 53], [16, 53]]
  - [[26, 53], [45, 53]]
  - [[47, 53], [60, 53]]
  # Main corridor, south side. Open at x 7..9 (exit-2 passage), 21..23 and 37..39 (wing corridors).
  - [[0, 51], [7, 51]]
  - [[9, 51], [21, 51], [21, 38]]         # continues south as the west corridor's west wall
  - [[39, 0], [39, 51], [60, 51]]          # east corridor's east wall, then the corridor's south side
  # Lobby side walls (the lobby opens onto the main corridor over its full 10 m width).
  - [[16, 53], [16, 62]]
  - [[26, 53], [26, 62]]
  # North row partitions: two offices west of the lobby; east of it the conference room (hide-3),
  # two offices, the exit-3 passage and two more offices.
  - [[8, 53], [8, 62]]
  - [[33, 53], [33, 62]]
  - [[40, 53], [40, 62]]
  - [[45, 53], [45, 62]]                   # exit-3 passage, west side
  - [[47, 53], [47, 62]]                   # exit-3 passage, east side
  - [[53, 53], [53, 62]]
  # West arm, south row: one office, the exit-2 passage, an open office reaching into the wing.
  - [[7, 44], [7, 51]]
  - [[9, 44], [9, 51]]
  - [[15, 44], [21, 44]]
  # East arm, south row: an open office reaching into the wing, and the corner office (hide-4).
  - [[39, 44], [45, 44]]
  - [[51, 44], [51, 51]]

  # --- south wing -------------------------------------------------------------------------
  # West corridor's west wall south of the exit-5 passage.
  - [[21, 36], [21, 0]]
  # Core north of the middle cross corridor: restrooms, storage room, copy room.
  - [[23, 38], [23, 51], [37, 51], [37, 38]]
  - [[23, 38], [37, 38]]
  - [[23, 46], [37, 46]]                   # restrooms | storage and copy room
  - [[30, 46], [30, 51]]                   # women's | men's restroom
  - [[28, 38], [28, 46]]                   # storage | copy room
  # Core south of the middle cross corridor: open-plan office, break room, meeting room, training room.
  - [[23, 36], [23, 7], [37, 7], [37, 36]]
  - [[23, 36], [37, 36]]
  - [[23, 21], [37, 21]]                   # open-plan office | break and meeting rooms
  - [[30, 15], [30, 21]]                   # break room | meeting room
  - [[23, 15], [37, 15]]                   # break and meeting rooms | training room
  # South end: two rooms either side of the exit-6 vestibule.
  - [[21, 5], [27, 5], [27, 0]]
  - [[33, 0], [33, 5], [39, 5]]
  # West row of offices (x 15..21); y 36..38 is the exit-5 passage.
  - [[15, 38], [21, 38]]
  - [[15, 36], [21, 36]]
  - [[15, 29], [21, 29]]
  - [[15, 22], [21, 22]]
  - [[15, 12], [21, 12]]
  # East row of offices (x 39..45).
  - [[39, 36], [45, 36]]
  - [[39, 28], [45, 28]]
  - [[39, 20], [45, 20]]
  - [[39, 12], [45, 12]]

doors:
  # North row, onto the main corridor (y 53).
  - {at: [4, 53], width: 0.9}
  - {at: [12, 53], width: 0.9}
  - {at: [29.5, 53], width: 1.8}          # conference room (hide-3), double door
  - {at: [36.5, 53], width: 0.9}
  - {at: [42.5, 53], width: 0.9}
  - {at: [50, 53], width: 0.9}
  - {at: [56.5, 53], width: 0.9}
  # Arms, south row, onto the main corridor (y 51).
  - {at: [3.5, 51], width: 0.9}
  - {at: [15, 51], width: 1.2}            # west open office
  - {at: [45, 51], width: 1.2}            # east open office
  - {at: [55.5, 51], width: 0.9}          # corner office (hide-4)
  # Core, onto the main corridor: restrooms.
  - {at: [26.5, 51], width: 0.9}
  - {at: [33.5, 51], width: 0.9}          # men's restroom (hide-2)
  # Core, onto the wing corridors and the middle cross corridor.
  - {at: [25.5, 38], width: 0.9}          # storage (hide-1), off the middle cross corridor
  - {at: [37, 42], width: 0.9}            # copy room
  - {at: [23, 31], width: 1.2}            # open-plan office, west door
  - {at: [37, 26], width: 1.2}            # open-plan office, east door
  - {at: [23, 18], width: 0.9}            # break room
  - {at: [37, 18], width: 0.9}            # meeting room
  - {at: [23, 11], width: 1.2}            # training room
  # South end rooms, onto the south cross corridor.
  - {at: [24, 5], width: 0.9}
  - {at: [36, 5], width: 0.9}
  # West row, onto the west corridor (x 21).
  - {at: [21, 41], width: 0.9}
  - {at: [21, 32.5], width: 0.9}
  - {at: [21, 25.5], width: 0.9}
  - {at: [21, 17], width: 0.9}
  - {at: [21, 9], width: 0.9}
  # East row, onto the east corridor (x 39).
  - {at: [39, 40], width: 0.9}
  - {at: [39, 32], width: 0.9}
  - {at: [39, 23], width: 0.9}
  - {at: [39, 16], width: 0.9}
  - {at: [39, 8.5], width: 0.9}

exits:
  # The main entrance in the north facade opens into the lobby, right above the west corridor.
  - {id: entrance, role: main_entrance, at: [21, 62], width: 2.0}
  - {id: exit-1, at: [0, 52], width: 1.8}     # west end of the main corridor
  - {id: exit-2, at: [8, 44], width: 1.2}     # west arm, south facade, through a short passage
  - {id: exit-3, at: [46, 62], width: 1.2}    # north facade, east, through a short passage
  - {id: exit-4, at: [60, 52], width: 1.8}    # east end of the main corridor
  - {id: exit-5, at: [15, 37], width: 1.2}    # south wing, west facade, end of the middle cross corridor
  - {id: exit-6, at: [30, 0], width: 1.8}     # south wing, south facade, through the vestibule
  - {id: exit-7, at: [45, 26], width: 1.2}    # added: south wing, east facade

hiding_places:
  # Rooms people hide in. The area is where they shelter: the part of the room away from the
  # door, out of sight from the corridor. Capacities in people.
  - {id: hide-1, area: [[23.2, 42], [27.8, 42], [27.8, 45.8], [23.2, 45.8]], capacity: 8}        # storage room
  - {id: hide-2, area: [[30.2, 46.2], [36.8, 46.2], [36.8, 48.5], [30.2, 48.5]], capacity: 10}   # men's restroom
  - {id: hide-3, area: [[26.2, 56], [32.8, 56], [32.8, 61.5], [26.2, 61.5]], capacity: 20}       # conference room
  - {id: hide-4, area: [[51.3, 44.5], [59.5, 44.5], [59.5, 47.5], [51.3, 47.5]], capacity: 10}   # corner office

obstacles:
  # Desks and tables are below eye level: they block walking, not sight. Columns block both.
  - {area: [[24, 55.5], [25.5, 55.5], [25.5, 58.5], [24, 58.5]], blocks_sight: false}   # reception desk
  - {area: [[25, 23.5], [29, 23.5], [29, 25.1], [25, 25.1]], blocks_sight: false}       # open-plan desks
  - {area: [[31, 23.5], [35, 23.5], [35, 25.1], [31, 25.1]], blocks_sight: false}
  - {area: [[25, 32], [29, 32], [29, 33.6], [25, 33.6]], blocks_sight: false}
  - {area: [[31, 32], [35, 32], [35, 33.6], [31, 33.6]], blocks_sight: false}
  - {area: [[26.75, 28.25], [27.25, 28.25], [27.25, 28.75], [26.75, 28.75]]}             # column
  - {area: [[32.75, 28.25], [33.25, 28.25], [33.25, 28.75], [32.75, 28.75]]}             # column
  - {area: [[27.5, 57], [31.5, 57], [31.5, 59.5], [27.5, 59.5]], blocks_sight: false}   # conference table
  - {area: [[25, 9], [35, 9], [35, 9.8], [25, 9.8]], blocks_sight: false}               # training room tables
  - {area: [[25, 12], [35, 12], [35, 12.8], [25, 12.8]], blocks_sight: false}
  - {area: [[10.5, 46], [14, 46], [14, 47.4], [10.5, 47.4]], blocks_sight: false}       # west open office desks
  - {area: [[16, 46], [19.5, 46], [19.5, 47.4], [16, 47.4]], blocks_sight: false}
  - {area: [[40.5, 46], [44, 46], [44, 47.4], [40.5, 47.4]], blocks_sight: false}       # east open office desks
  - {area: [[46, 46], [49.5, 46], [49.5, 47.4], [46, 47.4]], blocks_sight: false}

# The shooter starts anywhere in this 4 x 4 m square just inside the entrance, in the lobby.
shooter_spawn: {center: [21, 59.5], size: [4, 4]}

occupants: {count: 100}

elements: []
