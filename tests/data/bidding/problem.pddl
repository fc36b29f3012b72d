(define (problem courier-1) (:domain courier)
  (:objects r - bot home depot - place)
  (:init (at r home))
  (:goal (at r depot)))
