(define (domain d) (:requirements :typing) (:types a) (:predicates (p ?x - a))
 (:durative-action m :parameters (?x - a) :duration (= ?duration 2)
  :condition (and (at start (p ?x)) (over all (p ?x))) :effect (and (at end (not (p ?x))))))