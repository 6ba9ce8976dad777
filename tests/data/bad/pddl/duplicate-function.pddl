; one function declared twice
(define (domain broken)
  (:requirements :strips :action-costs)
  (:predicates (p))
  (:functions (total-cost) - number (total-cost) - number)
  (:action a :parameters () :effect (and (p) (increase (total-cost) 1))))
