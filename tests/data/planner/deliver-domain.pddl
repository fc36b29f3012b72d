; Numbers, durations from functions and a timed initial literal (written for parex): the robot
; must charge before its second move, and the office opens only at time 12.
(define (domain deliver)
  (:requirements :typing :durative-actions :fluents :timed-initial-literals)
  (:types robot place)
  (:predicates (at ?r - robot ?p - place) (link ?a ?b - place) (open ?p - place)
               (carrying ?r - robot) (delivered ?p - place) (dock ?p - place))
  (:functions (dist ?a ?b - place) (battery ?r - robot))
  (:durative-action move
    :parameters (?r - robot ?a ?b - place)
    :duration (= ?duration (dist ?a ?b))
    :condition (and (at start (at ?r ?a)) (at start (link ?a ?b)) (at start (>= (battery ?r) (dist ?a ?b)))
                    (at end (open ?b)))
    :effect (and (at start (not (at ?r ?a))) (at end (at ?r ?b)) (at start (decrease (battery ?r) (dist ?a ?b)))))
  (:durative-action charge
    :parameters (?r - robot ?p - place)
    :duration (= ?duration 2)
    :condition (and (at start (dock ?p)) (over all (at ?r ?p)))
    :effect (at end (increase (battery ?r) 5)))
  (:durative-action drop
    :parameters (?r - robot ?p - place)
    :duration (= ?duration 1)
    :condition (and (over all (at ?r ?p)) (at start (carrying ?r)))
    :effect (and (at start (not (carrying ?r))) (at end (delivered ?p)))))
