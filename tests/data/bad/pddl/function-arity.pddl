; `total-cost` takes no arguments
(define (domain broken)
  (:requirements :strips :typing :action-costs)
  (:types block)
  (:predicates (p ?x - block))
  (:functions (total-cost) - number)
  (:action a :parameters (?x - block) :effect (and (p ?x) (increase (total-cost ?x) 1))))
