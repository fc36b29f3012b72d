; SciRoc restaurant with 2 robots and four tables, of which three have ordered so far: the
; fourth table's order arrives while the robots serve the others (parex-ctl goal).
(define (problem sciroc-2-of-4)
  (:domain sciroc)
  (:objects robot1 robot2 - robot
            table_a table_b table_c table_d - table)
  (:init
    (kitchen_free)
    (robot_at robot1 kitchen) (robot_idle robot1)
    (robot_at robot2 kitchen) (robot_idle robot2))
  (:goal (and (paid table_a) (paid table_b) (paid table_c))))
