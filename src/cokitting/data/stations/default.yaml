# The bundled default station, modelled on the thesis's set-up (section 5.1.2): two gravity
# racks side by side, 32 boxes of three sizes (9x9x14, 14x14x5 and 8x8x11 cm), five of
# 5-6 kg, five the robot cannot pick (out of its reach, or not held by its gripper).
#
# The values are ILLUSTRATIVE, not measurements: the thesis gives neither the positions
# nor the durations of its objects. Human durations grow with the walk from the box
# (x = 0) and for the low and top shelves and heavy boxes; robot durations grow with the
# distance from the robot's end of the rack (x = 1.6 m). Objects 1, 2 and 5 sit where the
# robot cannot reach. Strains are not listed: each
# comes from the ergonomic function for the worker below (height, object height, weight).
name: default
description: >-
  Two gravity racks of 16 boxes each, after the thesis's experimental cell (section 5.1.2);
  illustrative values.
rack:
  length: 1.6           # m, from the box end (x = 0, the worker's side) to the robot's end
  # The 32 slots: lanes 1-4 of gravity rack A (x 0.10-0.70 m, shelves at 30, 60, 90 and
  # 120 cm) and of rack B (x 0.90-1.50 m, shelves at 45, 75, 105 and 135 cm). The wide lanes
  # (those of the 14x14x5 boxes) take any of the three sizes, the narrow ones 9x9x14 and
  # 8x8x11. Three low slots at the box end are out of the robot's reach. The objects below
  # name their slot; their durations were set for where they sit, and change by the rack's
  # pick times (the defaults: docs/simulation.md) if the layout study moves them.
  slots:
    - {id: A1-30, rack: A, x: 0.10, height: 30, sizes: [9x9x14, 8x8x11], robot_reach: false, note: "out of the robot's reach"}
    - {id: A1-60, rack: A, x: 0.10, height: 60, sizes: [9x9x14, 14x14x5, 8x8x11], robot_reach: false, note: "out of the robot's reach"}
    - {id: A1-90, rack: A, x: 0.10, height: 90, sizes: [9x9x14, 8x8x11]}
    - {id: A1-120, rack: A, x: 0.10, height: 120, sizes: [9x9x14, 8x8x11]}
    - {id: A2-30, rack: A, x: 0.30, height: 30, sizes: [9x9x14, 14x14x5, 8x8x11], robot_reach: false, note: "out of the robot's reach"}
    - {id: A2-60, rack: A, x: 0.30, height: 60, sizes: [9x9x14, 8x8x11]}
    - {id: A2-90, rack: A, x: 0.30, height: 90, sizes: [9x9x14, 8x8x11]}
    - {id: A2-120, rack: A, x: 0.30, height: 120, sizes: [9x9x14, 14x14x5, 8x8x11]}
    - {id: A3-30, rack: A, x: 0.50, height: 30, sizes: [9x9x14, 8x8x11]}
    - {id: A3-60, rack: A, x: 0.50, height: 60, sizes: [9x9x14, 8x8x11]}
    - {id: A3-90, rack: A, x: 0.50, height: 90, sizes: [9x9x14, 14x14x5, 8x8x11]}
    - {id: A3-120, rack: A, x: 0.50, height: 120, sizes: [9x9x14, 8x8x11]}
    - {id: A4-30, rack: A, x: 0.70, height: 30, sizes: [9x9x14, 8x8x11]}
    - {id: A4-60, rack: A, x: 0.70, height: 60, sizes: [9x9x14, 14x14x5, 8x8x11]}
    - {id: A4-90, rack: A, x: 0.70, height: 90, sizes: [9x9x14, 8x8x11]}
    - {id: A4-120, rack: A, x: 0.70, height: 120, sizes: [9x9x14, 8x8x11]}
    - {id: B1-45, rack: B, x: 0.90, height: 45, sizes: [9x9x14, 8x8x11]}
    - {id: B1-75, rack: B, x: 0.90, height: 75, sizes: [9x9x14, 14x14x5, 8x8x11]}
    - {id: B1-105, rack: B, x: 0.90, height: 105, sizes: [9x9x14, 8x8x11]}
    - {id: B1-135, rack: B, x: 0.90, height: 135, sizes: [9x9x14, 8x8x11]}
    - {id: B2-45, rack: B, x: 1.10, height: 45, sizes: [9x9x14, 14x14x5, 8x8x11]}
    - {id: B2-75, rack: B, x: 1.10, height: 75, sizes: [9x9x14, 8x8x11]}
    - {id: B2-105, rack: B, x: 1.10, height: 105, sizes: [9x9x14, 8x8x11]}
    - {id: B2-135, rack: B, x: 1.10, height: 135, sizes: [9x9x14, 14x14x5, 8x8x11]}
    - {id: B3-45, rack: B, x: 1.30, height: 45, sizes: [9x9x14, 8x8x11]}
    - {id: B3-75, rack: B, x: 1.30, height: 75, sizes: [9x9x14, 8x8x11]}
    - {id: B3-105, rack: B, x: 1.30, height: 105, sizes: [9x9x14, 14x14x5, 8x8x11]}
    - {id: B3-135, rack: B, x: 1.30, height: 135, sizes: [9x9x14, 8x8x11]}
    - {id: B4-45, rack: B, x: 1.50, height: 45, sizes: [9x9x14, 8x8x11]}
    - {id: B4-75, rack: B, x: 1.50, height: 75, sizes: [9x9x14, 14x14x5, 8x8x11]}
    - {id: B4-105, rack: B, x: 1.50, height: 105, sizes: [9x9x14, 8x8x11]}
    - {id: B4-135, rack: B, x: 1.50, height: 135, sizes: [9x9x14, 8x8x11]}
worker:
  id: worker            # whose recorded picks these are (runs record it)
  height: 180           # cm
  hand: right
  ergonomic_model: thesis  # Fig. 3.6, interpolated to the worker's height
box_change_time: 10.0   # s
alpha: 0.8
kits:
  random: {count: 20, min_objects: 6, max_objects: 9}   # as in section 5.3
simulation:
  # The simulated worker: a profile (nominal, typical, novice, tiring), any field overridden:
  # cv (per-pick noise), bias_cv (per-object factor), duration_factor, strain_slowdown (per
  # REBA point), warmup {first_kit, learning_rate}, fatigue {per_hour, per_1000_strain},
  # delays {probability, mean, cv}. nominal: unbiased around human_duration, cv 0.25.
  human: {profile: nominal, distribution: lognormal, cv: 0.25}
  box_change: {distribution: lognormal, cv: 0.15}
  robot: {profile: nominal, distribution: fixed}      # or typical: D^r off by a factor per object
  human_remaining: zero                             # the thesis's assumption; or expected
  solver: cpsat
  time_limit: 10.0
objects:
  # gravity rack A: shelves at 30, 60, 90, 120 cm
  - {id: "1", x: 0.10, height: 30, weight: 1.2, size: "9x9x14", human_duration: 4.8, slot: A1-30}
  - {id: "2", x: 0.10, height: 60, weight: 0.7, size: "14x14x5", human_duration: 3.4, slot: A1-60}
  - {id: "3", x: 0.10, height: 90, weight: 1.1, size: "8x8x11", human_duration: 3.4, robot_duration: 10.5, slot: A1-90}
  - {id: "4", x: 0.10, height: 120, weight: 1.5, size: "9x9x14", human_duration: 4.2, robot_duration: 11.0, slot: A1-120}
  - {id: "5", x: 0.30, height: 30, weight: 0.9, size: "14x14x5", human_duration: 5.1, slot: A2-30}
  - {id: "6", x: 0.30, height: 60, weight: 0.9, size: "8x8x11", human_duration: 3.7, robot_duration: 9.9, slot: A2-60}
  - {id: "7", x: 0.30, height: 90, weight: 5.5, size: "9x9x14", human_duration: 4.7, robot_duration: 10.7, slot: A2-90}
  - {id: "8", x: 0.30, height: 120, weight: 0.8, size: "14x14x5", human_duration: 4.5, robot_can_pick: false, note: "the vacuum gripper cannot hold it", slot: A2-120}
  - {id: "9", x: 0.50, height: 30, weight: 1.1, size: "8x8x11", human_duration: 5.3, robot_duration: 10.8, slot: A3-30}
  - {id: "10", x: 0.50, height: 60, weight: 1.5, size: "9x9x14", human_duration: 4.0, robot_duration: 9.3, slot: A3-60}
  - {id: "11", x: 0.50, height: 90, weight: 0.6, size: "14x14x5", human_duration: 4.0, robot_duration: 9.3, slot: A3-90}
  - {id: "12", x: 0.50, height: 120, weight: 1.0, size: "8x8x11", human_duration: 4.8, robot_duration: 9.8, slot: A3-120}
  - {id: "13", x: 0.70, height: 30, weight: 1.3, size: "9x9x14", human_duration: 5.7, robot_duration: 10.2, slot: A4-30}
  - {id: "14", x: 0.70, height: 60, weight: 5.0, size: "14x14x5", human_duration: 5.2, robot_duration: 9.5, slot: A4-60}
  - {id: "15", x: 0.70, height: 90, weight: 1.2, size: "8x8x11", human_duration: 4.2, robot_duration: 8.7, slot: A4-90}
  - {id: "16", x: 0.70, height: 120, weight: 1.2, size: "9x9x14", human_duration: 5.0, robot_duration: 9.2, slot: A4-120}
  # gravity rack B: shelves at 45, 75, 105, 135 cm
  - {id: "17", x: 0.90, height: 45, weight: 1.2, size: "9x9x14", human_duration: 6.0, robot_duration: 9.6, slot: B1-45}
  - {id: "18", x: 0.90, height: 75, weight: 6.0, size: "14x14x5", human_duration: 5.6, robot_duration: 8.9, slot: B1-75}
  - {id: "19", x: 0.90, height: 105, weight: 1.1, size: "8x8x11", human_duration: 4.6, robot_duration: 8.1, slot: B1-105}
  - {id: "20", x: 0.90, height: 135, weight: 1.5, size: "9x9x14", human_duration: 5.4, robot_duration: 8.6, slot: B1-135}
  - {id: "21", x: 1.10, height: 45, weight: 0.9, size: "14x14x5", human_duration: 6.2, robot_duration: 9.0, slot: B2-45}
  - {id: "22", x: 1.10, height: 75, weight: 0.9, size: "8x8x11", human_duration: 4.9, robot_duration: 7.5, slot: B2-75}
  - {id: "23", x: 1.10, height: 105, weight: 1.3, size: "9x9x14", human_duration: 4.9, robot_duration: 7.5, slot: B2-105}
  - {id: "24", x: 1.10, height: 135, weight: 5.0, size: "14x14x5", human_duration: 6.7, robot_can_pick: false, note: "the vacuum gripper cannot hold it", slot: B2-135}
  - {id: "25", x: 1.30, height: 45, weight: 1.1, size: "8x8x11", human_duration: 6.6, robot_duration: 8.4, slot: B3-45}
  - {id: "26", x: 1.30, height: 75, weight: 1.5, size: "9x9x14", human_duration: 5.2, robot_duration: 6.9, slot: B3-75}
  - {id: "27", x: 1.30, height: 105, weight: 5.5, size: "14x14x5", human_duration: 6.2, robot_duration: 7.7, slot: B3-105}
  - {id: "28", x: 1.30, height: 135, weight: 1.0, size: "8x8x11", human_duration: 6.0, robot_duration: 7.4, slot: B3-135}
  - {id: "29", x: 1.50, height: 45, weight: 1.3, size: "9x9x14", human_duration: 6.8, robot_duration: 7.8, slot: B4-45}
  - {id: "30", x: 1.50, height: 75, weight: 0.8, size: "14x14x5", human_duration: 5.5, robot_duration: 6.3, slot: B4-75}
  - {id: "31", x: 1.50, height: 105, weight: 1.2, size: "8x8x11", human_duration: 5.5, robot_duration: 6.3, slot: B4-105}
  - {id: "32", x: 1.50, height: 135, weight: 1.2, size: "9x9x14", human_duration: 6.2, robot_duration: 6.8, slot: B4-135}
