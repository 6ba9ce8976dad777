; the predicates block is never closed
(define (domain broken)
  (:requirements :strips)
  (:predicates (p) (q)
  (:action a
    :parameters ()
    :effect (p)))
