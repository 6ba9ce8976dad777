(define (problem p1)
  (:domain d)
  (:objects a b)
  (:init (on a b)))
