; two actions of one name
(define (domain broken)
  (:requirements :strips)
  (:predicates (p))
  (:action a :parameters () :effect (p))
  (:action a :parameters () :effect (not (p))))
