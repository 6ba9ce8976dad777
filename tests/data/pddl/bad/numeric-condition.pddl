(define (domain broken)
  (:requirements :strips :numeric-fluents)
  (:predicates (moved))
  (:functions (fuel))
  (:action drive
    :parameters ()
    :precondition (>= (fuel) 1)
    :effect (moved)))
