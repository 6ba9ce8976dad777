(define (domain broken)
  (:requirements :strips)
  (:predicates (p))
  (:action a
    :parameters ()
    :effect (p))
