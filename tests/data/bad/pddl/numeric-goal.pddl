; a numeric comparison in a problem's goal
(define (problem p1)
  (:domain d)
  (:objects a)
  (:init (= (fuel) 3))
  (:goal (> (fuel) 1)))
