(define (domain broken)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x ?y - block))
  (:action unstack
    :parameters (?x - block)
    :precondition (on ?x ?y)
    :effect (not (on ?x ?y))))
