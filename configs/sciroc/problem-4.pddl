; SciRoc restaurant with 4 robot(s) and three tables.
(define (problem sciroc-4)
  (:domain sciroc)
  (:objects robot1 robot2 robot3 robot4 - robot
            table_a table_b table_c - table)
  (:init
    (kitchen_free)
    (robot_at robot1 kitchen) (robot_idle robot1)
    (robot_at robot2 kitchen) (robot_idle robot2)
    (robot_at robot3 kitchen) (robot_idle robot3)
    (robot_at robot4 kitchen) (robot_idle robot4))
  (:goal (and (paid table_a) (paid table_b) (paid table_c))))
