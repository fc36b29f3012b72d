; SciRoc restaurant with 3 robot(s) and three tables.
(define (problem sciroc-3)
  (:domain sciroc)
  (:objects robot1 robot2 robot3 - robot
            table_a table_b table_c - table)
  (:init
    (kitchen_free)
    (robot_at robot1 kitchen) (robot_idle robot1)
    (robot_at robot2 kitchen) (robot_idle robot2)
    (robot_at robot3 kitchen) (robot_idle robot3))
  (:goal (and (paid table_a) (paid table_b) (paid table_c))))
