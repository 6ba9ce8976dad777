; a requirement no planner knows
(define (domain broken)
  (:requirements :strips :teleportation)
  (:predicates (p))
  (:action a :parameters () :effect (p)))
