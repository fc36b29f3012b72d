; Two couriers whose moves take as long as the road is: one road fails while the other courier
; is still on its way, for replanning that lets a running step finish.
(define (domain pair)
  (:requirements :typing :durative-actions :fluents)
  (:types bot place)
  (:predicates (at ?b - bot ?p - place) (road ?from ?to - place))
  (:functions (length ?from ?to - place))
  (:durative-action move
    :parameters (?b - bot ?from ?to - place)
    :duration (= ?duration (length ?from ?to))
    :condition (and (at start (at ?b ?from)) (at start (road ?from ?to)))
    :effect (and (at start (not (at ?b ?from))) (at end (at ?b ?to)))))
