# A three-storey office: asi-design building, format 2 (docs/formats.md, "Buildings").
#
# Three open floors of 30 x 20 m, 3.5 m apart. At each end a stair enclosure (4 m deep, walled
# off from the floor, a 1.5 m door into it) holds a 1.2 m stair that joins all three storeys.
# Only the ground floor has exits: the main entrance in the south wall and each enclosure's
# door to the outside; the upper floors are left by the stairs. 100 occupants on each storey
# (more than the IBC business load of 43 per floor: validate warns, P192).
asi_layout: 2
name: Three-storey office
units: m
wall_thickness: {exterior: 0.3, interior: 0.15}   # every storey's, unless it gives its own

storeys:
  - id: 0
    name: Ground floor
    elevation: 0
    footprint:
      outline: [[0, 0], [30, 0], [30, 20], [0, 20]]
    walls:                                        # the two stair enclosures' inner walls
      - [[4, 0], [4, 20]]
      - [[26, 0], [26, 20]]
    doors:
      - {id: west-0, at: [4, 10], width: 1.5}
      - {id: east-0, at: [26, 10], width: 1.5}
    exits:
      - {id: main, role: main_entrance, at: [15, 0], width: 2.0}
      - {id: e-west, at: [0, 3], width: 1.8}      # the west enclosure's door to the outside
      - {id: e-east, at: [30, 3], width: 1.8}     # the east enclosure's
    occupants: {count: 100}
    shooter_spawn: {center: [15, 2.5], size: [4, 4]}

  - id: 1
    name: First floor
    elevation: 3.5
    footprint:
      outline: [[0, 0], [30, 0], [30, 20], [0, 20]]
    walls:
      - [[4, 0], [4, 20]]
      - [[26, 0], [26, 20]]
    doors:
      - {id: west-1, at: [4, 10], width: 1.5}
      - {id: east-1, at: [26, 10], width: 1.5}
    occupants: {count: 100}

  - id: 2
    name: Second floor
    elevation: 7
    footprint:
      outline: [[0, 0], [30, 0], [30, 20], [0, 20]]
    walls:
      - [[4, 0], [4, 20]]
      - [[26, 0], [26, 20]]
    doors:
      - {id: west-2, at: [4, 10], width: 1.5}
      - {id: east-2, at: [26, 10], width: 1.5}
    occupants: {count: 100}

stairs:                                           # 7 in risers, 11 in treads unless given
  - id: west
    storeys: [0, 1, 2]
    footprint: [[0.3, 6], [3.9, 6], [3.9, 14], [0.3, 14]]
    width: 1.2
  - id: east
    storeys: [0, 1, 2]
    footprint: [[26.1, 6], [29.7, 6], [29.7, 14], [26.1, 14]]
    width: 1.2
