(define (problem unstratified-1)
  (:domain unstratified)
  (:init)
  (:goal (p)))
