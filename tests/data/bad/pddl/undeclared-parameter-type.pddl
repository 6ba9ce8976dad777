; the parameter's type is not declared
(define (domain broken)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (clear ?x - block))
  (:action a
    :parameters (?x - blok)
    :effect (clear ?x)))
