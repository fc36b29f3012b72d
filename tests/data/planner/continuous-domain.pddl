(define (domain continuous)
  (:requirements :durative-actions :fluents :continuous-effects)
  (:functions (charge))
  (:durative-action recharge
    :parameters ()
    :duration (= ?duration 5)
    :condition (and)
    :effect (increase (charge) (* #t 2))))
