(define (domain broken)
  (:requirements :strips)
  (:predicates (p) (q))
  (:action a
    :parameters ()
    :precondition (p)
    :effect (q)
  (:action b
    :parameters ()
    :effect (not (q))))
