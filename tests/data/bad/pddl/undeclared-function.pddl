; `(total-cost)` is never declared
(define (domain broken)
  (:requirements :strips :action-costs)
  (:predicates (p))
  (:action a :parameters () :effect (and (p) (increase (total-cost) 1))))
