; A robot behind closed doors. Where it can go is derived (recursively, through open doors),
; and a room no robot can reach is "cut-off" (derived under a negation, one stratum higher).
(define (domain doors)
  (:requirements :strips :typing :durative-actions :derived-predicates :negative-preconditions
                 :universal-preconditions :existential-preconditions)
  (:types room robot)
  (:predicates (at ?r - robot ?x - room) (door ?a ?b - room) (open ?a ?b - room)
               (reachable ?r - robot ?x - room) (cut-off ?x - room) (inspected ?x - room))
  (:derived (reachable ?r - robot ?x - room) (at ?r ?x))
  (:derived (reachable ?r - robot ?x - room)
    (exists (?y - room) (and (reachable ?r ?y) (open ?y ?x))))
  (:derived (cut-off ?x - room) (forall (?r - robot) (not (reachable ?r ?x))))
  (:durative-action open-door
    :parameters (?r - robot ?a ?b - room)
    :duration (= ?duration 2)
    :condition (and (at start (reachable ?r ?a)) (over all (reachable ?r ?a)) (at start (door ?a ?b))
                    (at start (not (open ?a ?b))))
    :effect (and (at end (open ?a ?b)) (at end (open ?b ?a))))
  (:durative-action go
    :parameters (?r - robot ?a ?b - room)
    :duration (= ?duration 3)
    :condition (and (at start (at ?r ?a)) (at start (reachable ?r ?b)))
    :effect (and (at start (not (at ?r ?a))) (at end (at ?r ?b))))
  (:durative-action inspect
    :parameters (?r - robot ?x - room)
    :duration (= ?duration 1)
    :condition (and (at start (at ?r ?x)) (over all (at ?r ?x)))
    :effect (at end (inspected ?x))))
