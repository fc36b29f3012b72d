; SciRoc restaurant (the paper's evaluation): robots take orders at three tables, prepare them
; in the kitchen (one shared resource), serve, wait for the diners, and collect the payment.
; Durations are the paper's: move 2, ask_order 3, prepare_order 5, serve 1, wait_table 10,
; collect_payment 1.
(define (domain sciroc)
  (:requirements :strips :typing :durative-actions :negative-preconditions)
  (:types robot location - object
          table - location)
  (:constants kitchen - location)
  (:predicates
    (robot_at ?r - robot ?l - location)
    (robot_idle ?r - robot)          ; a robot does one thing at a time
    (kitchen_free)                   ; one order is prepared at a time
    (order_asked ?t - table)
    (holding ?r - robot ?t - table)  ; the robot carries the table's order
    (served ?t - table)
    (finished ?t - table)            ; the diners have eaten
    (paid ?t - table))

  (:durative-action move
    :parameters (?r - robot ?from ?to - location)
    :duration (= ?duration 2)
    :condition (and (at start (robot_at ?r ?from)) (at start (robot_idle ?r)))
    :effect (and (at start (not (robot_at ?r ?from))) (at start (not (robot_idle ?r)))
                 (at end (robot_at ?r ?to)) (at end (robot_idle ?r))))

  (:durative-action ask_order
    :parameters (?r - robot ?t - table)
    :duration (= ?duration 3)
    :condition (and (at start (robot_idle ?r)) (at start (not (order_asked ?t)))
                    (at start (robot_at ?r ?t)) (over all (robot_at ?r ?t)))
    :effect (and (at start (not (robot_idle ?r)))
                 (at end (order_asked ?t)) (at end (robot_idle ?r))))

  (:durative-action prepare_order
    :parameters (?r - robot ?k - location ?t - table)
    :duration (= ?duration 5)
    :condition (and (at start (robot_idle ?r)) (at start (kitchen_free)) (at start (order_asked ?t))
                    (at start (= ?k kitchen)) (at start (robot_at ?r ?k)) (over all (robot_at ?r ?k)))
    :effect (and (at start (not (robot_idle ?r))) (at start (not (kitchen_free)))
                 (at end (holding ?r ?t)) (at end (kitchen_free)) (at end (robot_idle ?r))))

  (:durative-action serve
    :parameters (?r - robot ?t - table)
    :duration (= ?duration 1)
    :condition (and (at start (robot_idle ?r)) (at start (holding ?r ?t))
                    (at start (robot_at ?r ?t)) (over all (robot_at ?r ?t)))
    :effect (and (at start (not (robot_idle ?r))) (at start (not (holding ?r ?t)))
                 (at end (served ?t)) (at end (robot_idle ?r))))

  (:durative-action wait_table
    :parameters (?t - table)
    :duration (= ?duration 10)
    :condition (at start (served ?t))
    :effect (at end (finished ?t)))

  (:durative-action collect_payment
    :parameters (?r - robot ?t - table)
    :duration (= ?duration 1)
    :condition (and (at start (robot_idle ?r)) (at start (finished ?t))
                    (at start (robot_at ?r ?t)) (over all (robot_at ?r ?t)))
    :effect (and (at start (not (robot_idle ?r)))
                 (at end (paid ?t)) (at end (robot_idle ?r))))
)
