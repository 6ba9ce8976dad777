(define (domain broken)
  (:predicates (on ?x ?y))
  (:action a :parameters (?x) :effect (on ?x)))
