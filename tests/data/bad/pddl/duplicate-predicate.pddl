; a predicate declared twice with other arities
(define (domain broken)
  (:requirements :strips)
  (:predicates (p) (p ?x))
  (:action a :parameters () :effect (p)))
