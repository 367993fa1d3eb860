# A three-storey school: the reference building of asi-design's format 2 (docs/formats.md, "Buildings").
#
# Each storey is 80 x 25 m (2,000 m2): a 4 m corridor along its length between two rows of seven
# 10 x 10.5 m classrooms, and at either end a 5 m deep stair enclosure, walled off from the
# corridor and entered through a 1.5 m door, holding a 1.5 m stair that joins all three storeys
# (4 m apart). The ground floor's middle south room is the lobby, with the main entrance; the
# middle north room is a hall with a door to the playground; each enclosure has a door to the
# outside. Upper storeys are left by the stairs only. Four classrooms a storey lock (protected
# hiding places of 30). 100 occupants a storey, 300 in all.
asi_layout: 2
name: Three-storey school
units: m
wall_thickness: {exterior: 0.3, interior: 0.15}

storeys:
  - id: 0
    name: Ground floor
    elevation: 0
    footprint:
      outline: [[0, 0], [80, 0], [80, 25], [0, 25]]
    walls: &w
      - [[5, 0], [5, 25]]                 # the stair enclosures
      - [[75, 0], [75, 25]]
      - [[5, 10.5], [75, 10.5]]           # the corridor
      - [[5, 14.5], [75, 14.5]]
      - [[15, 0], [15, 10.5]]
      - [[15, 14.5], [15, 25]]
      - [[25, 0], [25, 10.5]]
      - [[25, 14.5], [25, 25]]
      - [[35, 0], [35, 10.5]]
      - [[35, 14.5], [35, 25]]
      - [[45, 0], [45, 10.5]]
      - [[45, 14.5], [45, 25]]
      - [[55, 0], [55, 10.5]]
      - [[55, 14.5], [55, 25]]
      - [[65, 0], [65, 10.5]]
      - [[65, 14.5], [65, 25]]
    doors: &d0
      - {at: [5, 12.5], width: 1.5}       # into the stair enclosures
      - {at: [75, 12.5], width: 1.5}
      - {at: [10, 10.5], width: 0.9}
      - {at: [10, 14.5], width: 0.9}
      - {at: [20, 10.5], width: 0.9}
      - {at: [20, 14.5], width: 0.9}
      - {at: [30, 10.5], width: 0.9}
      - {at: [30, 14.5], width: 0.9}
      - {at: [40, 10.5], width: 3.0}
      - {at: [40, 14.5], width: 0.9}
      - {at: [50, 10.5], width: 0.9}
      - {at: [50, 14.5], width: 0.9}
      - {at: [60, 10.5], width: 0.9}
      - {at: [60, 14.5], width: 0.9}
      - {at: [70, 10.5], width: 0.9}
      - {at: [70, 14.5], width: 0.9}
    exits:
      - {id: main, role: main_entrance, at: [40, 0], width: 2.4}   # into the lobby
      - {id: playground, at: [40, 25], width: 1.8}                 # from the hall
      - {id: west-stair-out, at: [0, 5], width: 1.2}
      - {id: east-stair-out, at: [80, 5], width: 1.2}
    shooter_spawn: {center: [40, 2.5], size: [4, 4]}
    hiding_places:
      - {id: room-02s, area: [[15.1, 0.3], [24.9, 0.3], [24.9, 10.4], [15.1, 10.4]], capacity: 30, protected: true}
      - {id: room-04n, area: [[35.1, 14.6], [44.9, 14.6], [44.9, 24.7], [35.1, 24.7]], capacity: 30, protected: true}
      - {id: room-05s, area: [[45.1, 0.3], [54.9, 0.3], [54.9, 10.4], [45.1, 10.4]], capacity: 30, protected: true}
      - {id: room-07n, area: [[65.1, 14.6], [74.9, 14.6], [74.9, 24.7], [65.1, 24.7]], capacity: 30, protected: true}
    occupants: {count: 100}
  - id: 1
    name: First floor
    elevation: 4
    footprint:
      outline: [[0, 0], [80, 0], [80, 25], [0, 25]]
    walls: *w
    doors: &d
      - {at: [5, 12.5], width: 1.5}       # into the stair enclosures
      - {at: [75, 12.5], width: 1.5}
      - {at: [10, 10.5], width: 0.9}
      - {at: [10, 14.5], width: 0.9}
      - {at: [20, 10.5], width: 0.9}
      - {at: [20, 14.5], width: 0.9}
      - {at: [30, 10.5], width: 0.9}
      - {at: [30, 14.5], width: 0.9}
      - {at: [40, 10.5], width: 0.9}
      - {at: [40, 14.5], width: 0.9}
      - {at: [50, 10.5], width: 0.9}
      - {at: [50, 14.5], width: 0.9}
      - {at: [60, 10.5], width: 0.9}
      - {at: [60, 14.5], width: 0.9}
      - {at: [70, 10.5], width: 0.9}
      - {at: [70, 14.5], width: 0.9}
    hiding_places:
      - {id: room-12s, area: [[15.1, 0.3], [24.9, 0.3], [24.9, 10.4], [15.1, 10.4]], capacity: 30, protected: true}
      - {id: room-14n, area: [[35.1, 14.6], [44.9, 14.6], [44.9, 24.7], [35.1, 24.7]], capacity: 30, protected: true}
      - {id: room-15s, area: [[45.1, 0.3], [54.9, 0.3], [54.9, 10.4], [45.1, 10.4]], capacity: 30, protected: true}
      - {id: room-17n, area: [[65.1, 14.6], [74.9, 14.6], [74.9, 24.7], [65.1, 24.7]], capacity: 30, protected: true}
    occupants: {count: 100}
  - id: 2
    name: Second floor
    elevation: 8
    footprint:
      outline: [[0, 0], [80, 0], [80, 25], [0, 25]]
    walls: *w
    doors: *d
    hiding_places:
      - {id: room-22s, area: [[15.1, 0.3], [24.9, 0.3], [24.9, 10.4], [15.1, 10.4]], capacity: 30, protected: true}
      - {id: room-24n, area: [[35.1, 14.6], [44.9, 14.6], [44.9, 24.7], [35.1, 24.7]], capacity: 30, protected: true}
      - {id: room-25s, area: [[45.1, 0.3], [54.9, 0.3], [54.9, 10.4], [45.1, 10.4]], capacity: 30, protected: true}
      - {id: room-27n, area: [[65.1, 14.6], [74.9, 14.6], [74.9, 24.7], [65.1, 24.7]], capacity: 30, protected: true}
    occupants: {count: 100}

stairs:
  - {id: west, storeys: [0, 1, 2], footprint: [[0.3, 8.5], [4.9, 8.5], [4.9, 16.5], [0.3, 16.5]], width: 1.5}
  - {id: east, storeys: [0, 1, 2], footprint: [[75.1, 8.5], [79.7, 8.5], [79.7, 16.5], [75.1, 16.5]], width: 1.5}
