; A door opens by itself at a known time (a timed initial literal) while a robot rests: the
; knowledge base changes between the plan's happenings.
(define (domain til)
  (:requirements :typing :durative-actions :timed-initial-literals)
  (:types robot door)
  (:predicates (open ?d - door) (rested ?r - robot))
  (:durative-action rest
    :parameters (?r - robot)
    :duration (= ?duration 6)
    :condition ()
    :effect (at end (rested ?r))))
