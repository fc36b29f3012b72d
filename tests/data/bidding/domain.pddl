; One robot-agnostic move, for the bidding tests.
(define (domain courier)
  (:requirements :typing :durative-actions)
  (:types bot place)
  (:predicates (at ?b - bot ?p - place))
  (:durative-action move
    :parameters (?b - bot ?from ?to - place)
    :duration (= ?duration 2)
    :condition (at start (at ?b ?from))
    :effect (and (at start (not (at ?b ?from))) (at end (at ?b ?to)))))
