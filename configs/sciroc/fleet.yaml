# The SciRoc restaurant fleet: one agent per robot, and the diners of all tables (wait_table).
# A robot's move takes distance / speed plan seconds on this map (2 between any two places,
# as the domain plans it).
map:
  move_action: move
  speed: 1.0
  locations:
    kitchen: [0.0, 0.0]
    table_a: [2.0, 0.0]
    table_b: [1.0, 1.7320508]
    table_c: [-1.0, 1.7320508]
agents:
  - id: robot1
    can: ["move robot1 * *", "ask_order robot1 *", "prepare_order robot1 kitchen *", "serve robot1 *", "collect_payment robot1 *"]
    seed: 11
  - id: robot2
    can: ["move robot2 * *", "ask_order robot2 *", "prepare_order robot2 kitchen *", "serve robot2 *", "collect_payment robot2 *"]
    seed: 12
  - id: robot3
    can: ["move robot3 * *", "ask_order robot3 *", "prepare_order robot3 kitchen *", "serve robot3 *", "collect_payment robot3 *"]
    seed: 13
  - id: robot4
    can: ["move robot4 * *", "ask_order robot4 *", "prepare_order robot4 kitchen *", "serve robot4 *", "collect_payment robot4 *"]
    seed: 14
  - id: diners
    can: ["wait_table *"]
    concurrency: 3
    seed: 15
