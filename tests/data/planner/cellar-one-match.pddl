; One match burns 5 s and a fuse takes 2 s with one hand: three fuses cannot be mended.
(define (problem cellar-one-match)
  (:domain cellar)
  (:objects m1 - match f1 f2 f3 - fuse)
  (:init (handfree) (unused m1))
  (:goal (and (mended f1) (mended f2) (mended f3))))
