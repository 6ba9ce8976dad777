; one parameter name twice
(define (domain broken)
  (:requirements :strips)
  (:predicates (on ?x ?y))
  (:action a :parameters (?x ?x) :effect (on ?x ?x)))
