; Required concurrency (after IPC 2011 match-cellar, written for parex): a fuse can only be
; mended while a match burns, so mend-fuse must run inside light-match.
(define (domain cellar)
  (:requirements :typing :durative-actions)
  (:types match fuse)
  (:predicates (handfree) (light) (unused ?m - match) (mended ?f - fuse))
  (:durative-action light-match
    :parameters (?m - match)
    :duration (= ?duration 5)
    :condition (at start (unused ?m))
    :effect (and (at start (not (unused ?m))) (at start (light)) (at end (not (light)))))
  (:durative-action mend-fuse
    :parameters (?f - fuse)
    :duration (= ?duration 2)
    :condition (and (at start (handfree)) (over all (light)))
    :effect (and (at start (not (handfree))) (at end (mended ?f)) (at end (handfree)))))
