(define (problem derived-1)
  (:domain derived)
  (:init)
  (:goal (b)))
