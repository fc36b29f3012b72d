; The courier domain with a second way to the depot (through the yard), for replanning.
(define (problem courier-replan) (:domain courier)
  (:objects r - bot home depot yard - place)
  (:init (at r home))
  (:goal (at r depot)))
