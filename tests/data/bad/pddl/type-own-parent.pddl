; a type declared as its own parent
(define (domain broken)
  (:requirements :strips :typing)
  (:types block - block)
  (:predicates (clear ?x - block))
  (:action a :parameters (?x - block) :effect (clear ?x)))
