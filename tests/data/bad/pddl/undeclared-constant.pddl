; `table1` is neither a parameter nor a declared constant
(define (domain broken)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x - block ?y - block))
  (:action put
    :parameters (?x - block)
    :effect (on ?x table1)))
