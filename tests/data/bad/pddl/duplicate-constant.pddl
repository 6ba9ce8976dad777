; one constant declared twice
(define (domain broken)
  (:requirements :strips :typing)
  (:types block place)
  (:constants table - place a b - block table - place)
  (:predicates (on ?x - block ?y - place))
  (:action put :parameters (?x - block) :effect (on ?x table)))
