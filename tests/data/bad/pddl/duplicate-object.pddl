; one object declared twice
(define (problem p1)
  (:domain d)
  (:objects a b a)
  (:init (p a))
  (:goal (p b)))
