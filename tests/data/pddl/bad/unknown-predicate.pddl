(define (domain broken)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (clear ?x - block) (holding ?x - block))
  (:action pick
    :parameters (?x - block)
    :precondition (claer ?x)
    :effect (holding ?x)))
