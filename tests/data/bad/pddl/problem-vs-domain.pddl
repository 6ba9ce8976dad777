; a well-formed problem: diffed against a domain it is trouble, not a difference
(define (problem tiny)
  (:domain blocksworld)
  (:objects a b)
  (:init (clear a) (on a b))
  (:goal (on b a)))
