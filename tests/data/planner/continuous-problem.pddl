(define (problem continuous-1)
  (:domain continuous)
  (:init (= (charge) 0))
  (:goal (> (charge) 5)))
