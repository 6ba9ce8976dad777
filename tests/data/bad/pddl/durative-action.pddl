; temporal planning is not read
(define (domain broken)
  (:requirements :strips :durative-actions)
  (:predicates (p) (q))
  (:durative-action a
    :parameters ()
    :duration (= ?duration 5)
    :condition (at start (p))
    :effect (at end (q))))
