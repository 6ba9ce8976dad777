; `?y` is bound nowhere
(define (domain broken)
  (:requirements :strips)
  (:predicates (on ?x ?y))
  (:action drop
    :parameters (?x)
    :effect (on ?x ?y)))
