(define (problem p) (:domain rooms) (:objects r - robot a b - room)
 (:init (robot_at r a) (connected a b) (= (battery r) 50) (= (distance a b) 2) (at 3 (connected b a)))
 (:goal (and (robot_at r b))) (:metric minimize (total-time)))