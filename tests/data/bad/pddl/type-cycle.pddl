; a is a b, b is an a
(define (domain broken)
  (:requirements :strips :typing)
  (:types a - b b - a)
  (:predicates (p ?x - a))
  (:action act :parameters (?x - a) :effect (p ?x)))
