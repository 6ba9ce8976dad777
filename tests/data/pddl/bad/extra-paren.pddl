(define (domain broken)
  (:predicates (p))
  (:action a
    :parameters ()
    :effect (p)))
  (:action b
    :parameters ()
    :effect (not (p))))
