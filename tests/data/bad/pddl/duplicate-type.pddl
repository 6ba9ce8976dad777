; one type declared twice, under two parents
(define (domain broken)
  (:requirements :strips :typing)
  (:types block - object cube - block block - cube)
  (:predicates (clear ?x - block))
  (:action a :parameters (?x - block) :effect (clear ?x)))
