; only `increase` is read among numeric effects
(define (domain broken)
  (:requirements :strips :numeric-fluents)
  (:predicates (moved))
  (:functions (fuel))
  (:action drive
    :parameters ()
    :effect (and (moved) (decrease (fuel) 1))))
